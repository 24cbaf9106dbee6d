# Golden-image tests on a GitLab runner with no GPU: lavapipe renders. As written it tests volcast's own
# goldens from a checkout of volcast; for your own scenes, build volcast in before_script and point
# `volcast test` at your case folders.
golden:
  image: debian:12
  before_script:
    - scripts/install-deps.sh
    - scripts/build.sh
  script:
    - build/volcast test tests/golden --junit golden-report.xml -j 2
  artifacts:
    when: always
    reports:
      junit: golden-report.xml
    paths:
      - tests/golden/*/diff/
      - tests/golden/*/actual/
