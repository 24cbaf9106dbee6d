# cmake -DSPV=in.spv -DOUT=out.cpp -DNAME=dvr -P embed_spirv.cmake
# Writes volcast::shaders::NAME (a std::span<const uint32_t>) into OUT.
file(READ ${SPV} hex HEX)
string(LENGTH "${hex}" hex_length)
math(EXPR word_count "${hex_length} / 8")
# SPIR-V words are little-endian in the file: byte-swap each 8-hex-digit group into a 0x literal.
string(REGEX REPLACE "(..)(..)(..)(..)" "0x\\4\\3\\2\\1u," words "${hex}")
string(REGEX REPLACE "(0x........u,0x........u,0x........u,0x........u,0x........u,0x........u,0x........u,0x........u,)" "\\1\n" words "${words}")
file(WRITE ${OUT}.tmp
"// Generated from ${SPV}; do not edit.\n#include <cstdint>\n#include <span>\n"
"namespace volcast::shaders {\nnamespace { const std::uint32_t words[${word_count}] = {\n${words}\n}; }\n"
"extern const std::span<const std::uint32_t> ${NAME}{words, ${word_count}};\n}\n")
file(RENAME ${OUT}.tmp ${OUT})
