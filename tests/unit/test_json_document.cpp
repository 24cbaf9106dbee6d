// The strict JSON parser: values, locations of values and keys, and every rejection with its position.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "scene/json_document.h"

namespace volcast::scene {
namespace {

using nlohmann::json;

// The message of the InputError that parsing `text` throws, or "" when it parses.
std::string parse_error(const std::string& text) {
    try {
        JsonDocument::parse(text, "in.json");
    } catch (const InputError& error) {
        return error.what();
    }
    return "";
}

TEST(JsonDocument, ParsesValuesOfEveryType) {
    JsonDocument doc = JsonDocument::parse(
        R"({"s": "text", "i": -42, "f": 1.5e2, "t": true, "n": null, "a": [1, [2]], "o": {}})", "in.json");
    const json& root = doc.root();
    EXPECT_EQ(root.at("s"), "text");
    EXPECT_TRUE(root.at("i").is_number_integer());
    EXPECT_EQ(root.at("i").get<std::int64_t>(), -42);
    EXPECT_TRUE(root.at("f").is_number_float());
    EXPECT_DOUBLE_EQ(root.at("f").get<double>(), 150.0);
    EXPECT_EQ(root.at("t"), true);
    EXPECT_TRUE(root.at("n").is_null());
    EXPECT_EQ(root.at("a").at(1).at(0), 2);
    EXPECT_TRUE(root.at("o").is_object());
}

TEST(JsonDocument, UnderflowIsZeroAndOnlyOverflowIsAnError) {
    // About 1e-391: the exponent alone (e10) would say "large"; the zeros after the point say otherwise.
    const std::string tiny = "0." + std::string(400, '0') + "1e10";
    JsonDocument doc = JsonDocument::parse("[" + tiny + ", -" + tiny + ", 100e-400, 0.1e-400, 1e-310]", "in.json");
    EXPECT_EQ(doc.root()[0].get<double>(), 0.0);
    EXPECT_EQ(doc.root()[1].get<double>(), 0.0);
    EXPECT_TRUE(std::signbit(doc.root()[1].get<double>()));
    EXPECT_EQ(doc.root()[2].get<double>(), 0.0);
    EXPECT_EQ(doc.root()[3].get<double>(), 0.0);
    EXPECT_EQ(doc.root()[4].get<double>(), 1e-310);  // a denormal is kept, not flushed
    EXPECT_NE(parse_error("[0.0001e400]").find("is too large for a double"), std::string::npos);
    EXPECT_NE(parse_error("[1000e306]").find("is too large for a double"), std::string::npos);
    EXPECT_NE(parse_error("[0." + std::string(400, '0') + "1e800]").find("too large"), std::string::npos);
    // The literal is cut in the message.
    std::string huge = parse_error("[" + std::string(100'000, '9') + ".0]");
    EXPECT_NE(huge.find("is too large for a double"), std::string::npos) << huge;
    EXPECT_LT(huge.size(), 200u) << huge;
}

TEST(JsonDocument, IntegersBeyondInt64BecomeDoubles) {
    JsonDocument doc =
        JsonDocument::parse("[9223372036854775807, -9223372036854775808, 9223372036854775808, 1e-400]", "in.json");
    EXPECT_TRUE(doc.root()[0].is_number_integer());
    EXPECT_EQ(doc.root()[0].get<std::int64_t>(), INT64_MAX);
    EXPECT_EQ(doc.root()[1].get<std::int64_t>(), INT64_MIN);
    EXPECT_TRUE(doc.root()[2].is_number_float());
    EXPECT_DOUBLE_EQ(doc.root()[2].get<double>(), 9223372036854775808.0);
    EXPECT_EQ(doc.root()[3].get<double>(), 0.0);  // underflow rounds to zero, it is not an error
}

TEST(JsonDocument, RecordsLocationsOfValuesAndKeys) {
    const std::string text = "{\n  \"tf\": {\n    \"points\": [[0, 1],\n               [2, 3]]\n  }\n}";
    JsonDocument doc = JsonDocument::parse(text, "in.json");
    auto point = doc.location("/tf/points/1");
    ASSERT_TRUE(point);
    EXPECT_EQ(point->line, 4u);
    EXPECT_EQ(point->column, 16u);
    EXPECT_EQ(text[point->offset], '[');
    auto element = doc.location("/tf/points/1/1");
    ASSERT_TRUE(element);
    EXPECT_EQ(text[element->offset], '3');
    auto key = doc.key_location("/tf/points");
    ASSERT_TRUE(key);
    EXPECT_EQ(key->line, 3u);
    EXPECT_EQ(key->column, 5u);
    EXPECT_FALSE(doc.key_location("/tf/points/1"));  // array elements have no key
    auto root = doc.location("");
    ASSERT_TRUE(root);
    EXPECT_EQ(root->line, 1u);
    EXPECT_EQ(doc.where("/tf/points/1"), "in.json:4:16");
    EXPECT_EQ(doc.where_key("/tf/points"), "in.json:3:5");
}

TEST(JsonDocument, ColumnsCountCharactersNotBytes) {
    JsonDocument doc = JsonDocument::parse("{\"é\": 1, \"b\": 2}", "in.json");
    auto key = doc.key_location("/b");
    ASSERT_TRUE(key);
    EXPECT_EQ(key->column, 10u);  // "é" is two bytes but one column
    EXPECT_EQ(key->offset, 10u);
}

TEST(JsonDocument, CrLfLfAndLoneCrEachEndALine) {
    const char* const breaks[] = {"\n", "\r\n", "\r"};
    for (const char* br : breaks) {
        const std::string b = br;
        SCOPED_TRACE(b == "\n" ? "LF" : b == "\r" ? "CR" : "CRLF");
        JsonDocument doc = JsonDocument::parse("{" + b + "  \"a\": 1," + b + b + "  \"b\": [2," + b + "3]}", "in.json");
        EXPECT_EQ(doc.where("/a"), "in.json:2:8");
        EXPECT_EQ(doc.where_key("/b"), "in.json:4:3");
        EXPECT_EQ(doc.where("/b/1"), "in.json:5:1");
        EXPECT_EQ(parse_error("{" + b + "  \"a\": 1," + b + "  \"b\" 2" + b + "}").substr(0, 13), "in.json:3:7: ");
    }
    // Mixed endings: "\r\n" is one break, "\n\r" two.
    JsonDocument mixed = JsonDocument::parse("[\r\n1,\n\r2,\r3]", "in.json");
    EXPECT_EQ(mixed.where("/0"), "in.json:2:1");
    EXPECT_EQ(mixed.where("/1"), "in.json:4:1");
    EXPECT_EQ(mixed.where("/2"), "in.json:5:1");
}

TEST(JsonDocument, LocationsOnAVeryLongLineAreExact) {
    // Every value is located by scanning only the text since the previous one, so a one-line document of
    // megabytes is linear; positions must still be exact at its far end.
    std::string text = "[\"\xC3\xA9\"";  // one two-byte character first: columns count characters
    for (int i = 0; i < 200'000; ++i) text += ", 1.25";
    text += ", {\"last\": \"x\"}]";
    JsonDocument doc = JsonDocument::parse(text, "in.json");
    auto last = doc.location("/200001/last");
    ASSERT_TRUE(last);
    EXPECT_EQ(last->line, 1u);
    EXPECT_EQ(last->offset, text.size() - 5);
    EXPECT_EQ(last->column, text.size() - 5);  // offset + 1 - the extra byte of "é"
    EXPECT_EQ(doc.where("/100000"), "in.json:1:" + std::to_string(6 * 100'000 + 1));
    // An error after a long line reports its own position.
    std::string message = parse_error(text.substr(0, text.size() - 1) + "}");
    EXPECT_NE(message.find("in.json:1:" + std::to_string(text.size() - 1) + ": "), std::string::npos) << message;
}

TEST(JsonDocument, MemoryDoesNotGrowWithNestingTimesKeyLength) {
    // 64 objects deep under 4 KB keys, then 100000 numbers: one JSON pointer per value would be 256 KB each,
    // 25 GB in all. Locations are kept per value instead.
    const std::string key(4096, 'k');
    std::string text;
    for (int i = 0; i < 64; ++i) text += "{\"" + key + "\": ";
    text += "[0";
    for (int i = 1; i < 100'000; ++i) text += ",0";
    text += "]" + std::string(64, '}');
    JsonDocument doc = JsonDocument::parse(text, "in.json");
    std::string pointer;
    for (int i = 0; i < 64; ++i) pointer += "/" + key;
    auto last = doc.location(pointer + "/99999");
    ASSERT_TRUE(last);
    EXPECT_EQ(text[last->offset], '0');
    EXPECT_EQ(last->offset, text.size() - 66);
    auto key_at = doc.key_location(pointer);
    ASSERT_TRUE(key_at);
    EXPECT_EQ(key_at->offset, 63 * (key.size() + 5) + 1);
}

TEST(JsonDocument, MalformedJsonNamesFileLineColumnAndByteOffset) {
    EXPECT_EQ(parse_error("{\n  \"a\": 1,\n  \"b\" 2\n}"),
              "in.json:3:7: malformed JSON: unexpected '2', expected ':' after the key (byte offset 18)");
}

TEST(JsonDocument, RejectsDuplicateKeysAtTheSecondOne) {
    std::string message = parse_error("{\"a\": 1,\n \"a\": 2}");
    EXPECT_NE(message.find("in.json:2:2: malformed JSON: duplicate key \"a\""), std::string::npos) << message;
    EXPECT_NE(message.find("first defined at line 1, column 2"), std::string::npos) << message;
    EXPECT_NE(message.find("(byte offset 10)"), std::string::npos) << message;
    // Duplicates in different objects are fine; a long duplicate key is cut in the message.
    EXPECT_EQ(parse_error(R"({"a": {"a": 1}, "b": {"a": 2}})"), "");
    const std::string key(100'000, 'x');
    std::string cut = parse_error("{\"" + key + "\": 1, \"" + key + "\": 2}");
    EXPECT_NE(cut.find("duplicate key \"" + std::string(60, 'x') + "...\""), std::string::npos) << cut;
    EXPECT_LT(cut.size(), 200u);
}

TEST(JsonDocument, RejectsWhatRfc8259Forbids) {
    struct Case {
        const char* text;
        const char* expected;
    };
    const Case cases[] = {
        {"{} x", "in.json:1:4: malformed JSON: unexpected 'x' after the JSON value (byte offset 3)"},
        {"[NaN]", "in.json:1:2: malformed JSON: NaN is not valid JSON"},
        {"[Infinity]", "Infinity is not valid JSON"},
        {"[-Infinity]", "in.json:1:2: malformed JSON: -Infinity is not valid JSON"},
        {"[012]", "in.json:1:2: malformed JSON: leading zeros are not allowed"},
        {"[-01]", "leading zeros are not allowed"},
        {"[1.]", "expected a digit after the decimal point"},
        {"[1e]", "expected a digit in the exponent"},
        {"[-]", "expected a digit after '-'"},
        {"[1e400]", "in.json:1:2: malformed JSON: number 1e400 is too large for a double"},
        {"[-1.5e309]", "is too large for a double"},
        {"[\"a\tb\"]", "in.json:1:4: malformed JSON: unescaped control character U+0009 in a string (byte offset 3)"},
        {"[\"\\ud800\"]", "in.json:1:3: malformed JSON: lone high surrogate"},
        {"[\"\\ud800\\u0041\"]", "lone high surrogate"},
        {"[\"\\udc00\"]", "lone low surrogate"},
        {"[\"\\x\"]", "invalid escape \\x"},
        {"[\"\\u12G4\"]", "invalid \\u escape"},
        {"[\"abc", "unexpected end of input inside a string"},
        {"[1,]", "trailing comma before ']'"},
        {"{\"a\": 1,}", "trailing comma before '}'"},
        {"{\"a\" 1}", "expected ':' after the key"},
        {"{a: 1}", "expected a key in double quotes"},
        {"['a']", "strings must be in double quotes"},
        {"[1] // note", "unexpected '/' after the JSON value"},
        {"/* c */ {}", "comments are not allowed in JSON"},
        {"[tru]", "invalid literal, expected \"true\""},
        {"[1 2]", "expected ',' or ']'"},
        {"", "in.json:1:1: malformed JSON: empty document"},
        {"  \n ", "empty document"},
        {"[", "unexpected end of input"},
        {"[\"\xC3\"]", "invalid UTF-8"},
        {"[\"\xC0\xAF\"]", "invalid UTF-8"},      // overlong '/'
        {"[\"\xED\xA0\x80\"]", "invalid UTF-8"},  // an encoded surrogate
    };
    for (const Case& c : cases) {
        std::string message = parse_error(c.text);
        EXPECT_NE(message.find(c.expected), std::string::npos)
            << "text: " << c.text << "\nmessage: " << message << "\nexpected: " << c.expected;
        EXPECT_NE(message.find("(byte offset "), std::string::npos) << message;
    }
}

TEST(JsonDocument, DecodesUnicodeEscapes) {
    JsonDocument doc =
        JsonDocument::parse(R"(["\u00e9", "\ud83d\ude00", "\u0001", "\"\\\/\b\f\n\r\t", "\u20AC"])", "in.json");
    EXPECT_EQ(doc.root()[0].get<std::string>(), "\xC3\xA9");
    EXPECT_EQ(doc.root()[1].get<std::string>(), "\xF0\x9F\x98\x80");  // U+1F600 from a surrogate pair
    EXPECT_EQ(doc.root()[2].get<std::string>(), "\x01");
    EXPECT_EQ(doc.root()[3].get<std::string>(), "\"\\/\b\f\n\r\t");
    EXPECT_EQ(doc.root()[4].get<std::string>(), "\xE2\x82\xAC");
}

TEST(JsonDocument, RejectsNulInStringsAndKeysAtTheString) {
    // C APIs end a path at NUL: "nul\u0000.exr" would write a file named "nul".
    EXPECT_EQ(parse_error(R"({"path": "nul\u0000.exr"})"),
              "in.json:1:10: malformed JSON: NUL character (\\u0000) in a string (byte offset 9)");
    EXPECT_EQ(parse_error("{\n  \"a\\u0000b\": 1}"),
              "in.json:2:3: malformed JSON: NUL character (\\u0000) in a string (byte offset 4)");
    EXPECT_NE(parse_error(R"(["\u0000"])").find("NUL character"), std::string::npos);
}

TEST(JsonDocument, AcceptsRawUtf8AndSkipsAByteOrderMark) {
    JsonDocument doc = JsonDocument::parse("\xEF\xBB\xBF{\"k\": \"\xF0\x9F\x98\x80\"}", "in.json");
    EXPECT_EQ(doc.root().at("k").get<std::string>(), "\xF0\x9F\x98\x80");
}

TEST(JsonDocument, LimitsNestingDepthWithoutOverflowingTheStack) {
    std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
    EXPECT_NO_THROW(JsonDocument::parse(ok, "in.json"));

    std::string too_deep = std::string(kMaxJsonDepth + 1, '[') + std::string(kMaxJsonDepth + 1, ']');
    std::string message = parse_error(too_deep);
    EXPECT_NE(message.find("nesting deeper than 256 levels"), std::string::npos) << message;
    EXPECT_NE(message.find("(byte offset 256)"), std::string::npos) << message;

    // A hostile input far deeper than any stack could recurse through.
    EXPECT_NE(parse_error(std::string(1'000'000, '[')).find("nesting deeper"), std::string::npos);
    EXPECT_NE(parse_error(std::string(100'000, '{')).find("expected a key"), std::string::npos);
}

TEST(JsonDocument, PointersEscapeTildeAndSlash) {
    EXPECT_EQ(pointer_append("/a", "b/c~d"), "/a/b~1c~0d");
    EXPECT_EQ(pointer_append("", std::size_t{3}), "/3");
    JsonDocument doc = JsonDocument::parse(R"({"b/c~d": [10, 20]})", "in.json");
    const json* value = doc.find("/b~1c~0d/1");
    ASSERT_NE(value, nullptr);
    EXPECT_EQ(*value, 20);
    EXPECT_TRUE(doc.location("/b~1c~0d/1"));
    EXPECT_EQ(doc.find("/b~1c~0d/2"), nullptr);
    EXPECT_EQ(doc.find("/missing"), nullptr);
    EXPECT_EQ(doc.find("no-slash"), nullptr);
}

TEST(JsonDocument, ShortenCutsNamesForMessages) {
    EXPECT_EQ(shorten("spacing"), "spacing");
    EXPECT_EQ(shorten(std::string(60, 'a')), std::string(60, 'a'));
    EXPECT_EQ(shorten(std::string(61, 'a')), std::string(60, 'a') + "...");
    std::string accents;
    for (int i = 0; i < 70; ++i) accents += "\xC3\xA9";  // never split inside a character
    std::string expected;
    for (int i = 0; i < 60; ++i) expected += "\xC3\xA9";
    EXPECT_EQ(shorten(accents), expected + "...");
    EXPECT_EQ(shorten_pointer("/volume/" + std::string(100, 'k') + "/0"), "/volume/" + std::string(59, 'k') + ".../0");
    EXPECT_EQ(shorten_pointer("/" + std::string(58, 'k') + "~0~1"),
              "/" + std::string(58, 'k') + "...");  // no half escape
}

TEST(JsonDocument, SetPatchesValuesAndLabelsThem) {
    JsonDocument doc =
        JsonDocument::parse("{\n \"render\": {\"width\": 512, \"height\": 512},\n \"list\": [1]\n}", "in.json");
    doc.set("/render/width", json({{"deep", 1}}), "--set render.width={...}");
    EXPECT_EQ(doc.root()["render"]["width"]["deep"], 1);
    EXPECT_EQ(doc.where("/render/width"), "--set render.width={...}");
    EXPECT_EQ(doc.where("/render/width/deep"), "--set render.width={...}");
    EXPECT_EQ(doc.where_key("/render/width"), "--set render.width={...}");
    EXPECT_FALSE(doc.location("/render/width"));
    EXPECT_EQ(doc.where("/render/height"), "in.json:2:37");  // siblings keep their place in the text

    doc.set("/output/path", "x.png", "--set output.path=x.png");  // enclosing object created
    EXPECT_EQ(doc.root()["output"]["path"], "x.png");
    // The object the patch created is the patch's too: a message about it (an unknown key the patch
    // invented) names the patch, not the scene file.
    EXPECT_EQ(doc.where("/output"), "--set output.path=x.png");
    EXPECT_EQ(doc.where(""), "in.json:1:1");

    doc.set("/list/-", 2, "--set list.-=2");
    doc.set("/list/0", 0, "--set list.0=0");
    EXPECT_EQ(doc.root()["list"], json({0, 2}));
    EXPECT_EQ(doc.where("/list/1"), "--set list.-=2");

    try {
        doc.set("/list/0/x", 1, "--set list.0.x=1");
        ADD_FAILURE() << "setting through a number must fail";
    } catch (const InputError& error) {
        EXPECT_NE(std::string(error.what()).find("--set list.0.x=1: /list/0 is a number"), std::string::npos)
            << error.what();
    }
    EXPECT_THROW(doc.set("/list/5", 1, "--set list.5=1"), InputError);
    EXPECT_THROW(doc.set("bad", 1, "--set bad"), InputError);
}

}  // namespace
}  // namespace volcast::scene
