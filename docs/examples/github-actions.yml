# Golden-image tests on a GitHub-hosted runner with no GPU: lavapipe renders. As written it tests
# volcast's own goldens from a checkout of volcast (copy it to .github/workflows/golden.yml); for your
# own scenes, check volcast out beside them (a second actions/checkout with `repository:` and `path:
# volcast`) and point `volcast test` at your case folders.
name: golden images
on: [push, pull_request]
jobs:
  golden:
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
      - name: Install (lavapipe, glslang, the libraries) and build, as the README's commands do
        run: |
          scripts/install-deps.sh
          scripts/build.sh
      - name: Render and compare every case
        run: build/volcast test tests/golden --junit golden-report.xml -j 2
      - name: Report and difference pictures
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: golden
          path: |
            golden-report.xml
            tests/golden/*/diff/
            tests/golden/*/actual/
