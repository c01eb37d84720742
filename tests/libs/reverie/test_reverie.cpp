// Helper-library pieces (libs/) the perceivers and selectors stand on: the .npy
// reader (on files this test writes byte by byte), the Python-literal reader,
// the codebook and room classes, the demonstration pools (on small files and
// on the real MiC and FGR2R files), the ranking's tie rule and WordPiece.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <set>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mic/base/io.hpp"
#include "mic/formats/npy.hpp"
#include "mic/formats/pyliteral.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/reverie/demo_pool.hpp"
#include "mic/tokenizers/wordpiece.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace mic_support;
using mic::base::InputError;
using mic::base::read_text;

namespace {

fs::path scratch(const std::string& name) {
  return mic::testing::process_scratch() / name;
}

// A .npy written the way numpy does, independently of write_npy.
template <class T>
std::string npy_bytes(const std::string& descr, bool fortran, std::size_t rows, std::size_t cols,
                      const std::vector<T>& stored, int version = 1, bool swap = false) {
  std::string header = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                       ", 'shape': (" + std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  const std::size_t prefix = version == 1 ? 10 : 12;
  header.append((64 - (prefix + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(version);
  out += '\0';
  const std::size_t len = header.size();
  for (std::size_t k = 0; k < prefix - 8; ++k) out += static_cast<char>((len >> (8 * k)) & 0xFF);
  out += header;
  for (T v : stored) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (swap) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// m(r, c) = 10 r + c, stored in C or Fortran order.
template <class T>
std::vector<T> stored_values(std::size_t rows, std::size_t cols, bool fortran) {
  std::vector<T> v;
  if (fortran) {
    for (std::size_t c = 0; c < cols; ++c)
      for (std::size_t r = 0; r < rows; ++r) v.push_back(static_cast<T>(10.0 * r + c + 0.25));
  } else {
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < cols; ++c) v.push_back(static_cast<T>(10.0 * r + c + 0.25));
  }
  return v;
}

void expect_pattern(const MatrixRD& m, std::size_t rows, std::size_t cols) {
  ASSERT_EQ(m.rows(), static_cast<Eigen::Index>(rows));
  ASSERT_EQ(m.cols(), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) EXPECT_DOUBLE_EQ(m(r, c), 10.0 * r + c + 0.25) << r << "," << c;
}

}  // namespace

TEST(Npy, ReadsFloat32AndFloat64InCAndFortranOrder) {
  for (bool fortran : {false, true}) {
    const fs::path f32 = scratch(std::string("f32_") + (fortran ? "F" : "C") + ".npy");
    write_bytes(f32, npy_bytes<float>("<f4", fortran, 3, 4, stored_values<float>(3, 4, fortran)));
    expect_pattern(read_npy_double(f32.string()), 3, 4);
    EXPECT_FLOAT_EQ(read_npy_float(f32.string())(2, 3), 23.25f);

    const fs::path f64 = scratch(std::string("f64_") + (fortran ? "F" : "C") + ".npy");
    write_bytes(f64, npy_bytes<double>("<f8", fortran, 3, 4, stored_values<double>(3, 4, fortran)));
    expect_pattern(read_npy_double(f64.string()), 3, 4);
  }
}

TEST(Npy, ReadsBigEndianAndVersion2Headers) {
  const fs::path be = scratch("be.npy");
  write_bytes(be, npy_bytes<double>(">f8", false, 2, 5, stored_values<double>(2, 5, false), 1, /*swap=*/true));
  expect_pattern(read_npy_double(be.string()), 2, 5);
  const fs::path v2 = scratch("v2.npy");
  write_bytes(v2, npy_bytes<float>("<f4", true, 4, 2, stored_values<float>(4, 2, true), 2));
  expect_pattern(read_npy_double(v2.string()), 4, 2);
}

TEST(Npy, WriteThenReadRoundTrips) {
  MatrixRF m(2, 3);
  m << 1, 2, 3, 4, 5, 6.5f;
  const fs::path p = scratch("roundtrip.npy");
  write_npy(p.string(), m);
  EXPECT_EQ(read_npy_float(p.string()), m);
  EXPECT_EQ(read_text(p.string()).size() % 64, (6u * 4u) % 64u);  // data starts on a 64-byte boundary
}

TEST(Npy, RefusesWrongDtypeTruncationAndNonNpy) {
  const fs::path ints = scratch("ints.npy");
  write_bytes(ints, npy_bytes<std::int64_t>("<i8", false, 1, 2, {1, 2}));
  EXPECT_THROW(
      {
        try {
          read_npy_float(ints.string());
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("descr"), std::string::npos) << e.what();
          EXPECT_NE(std::string(e.what()).find("<i8"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  std::string cut = npy_bytes<float>("<f4", false, 3, 4, stored_values<float>(3, 4, false));
  cut.resize(cut.size() - 4);
  const fs::path truncated = scratch("truncated.npy");
  write_bytes(truncated, cut);
  EXPECT_THROW(read_npy_float(truncated.string()), InputError);
  const fs::path text = scratch("text.npy");
  write_bytes(text, "hello, not numpy");
  EXPECT_THROW(read_npy_float(text.string()), InputError);
  EXPECT_THROW(read_npy_float(scratch("missing.npy").string()), InputError);
}

TEST(Npy, ReadsTheGloveMatrixOfTheRelease) {
  const std::string file = std::string(MIC_TEST_DATA) + "/glove/train_glove.npy";
  const MatrixRD glove = read_npy_double(file);
  ASSERT_EQ(glove.rows(), 1144);
  ASSERT_EQ(glove.cols(), 300);
  // Every value against the file's bytes, read here without the reader: a
  // version 1.0 header (length at bytes 8-9) declaring little-endian float64
  // in C order, then the row-major data.
  const std::string bytes = read_text(file);
  const std::size_t header_len = static_cast<unsigned char>(bytes[8]) | static_cast<unsigned char>(bytes[9]) << 8;
  const std::string header = bytes.substr(10, header_len);
  ASSERT_NE(header.find("'descr': '<f8'"), std::string::npos) << header;
  ASSERT_NE(header.find("'fortran_order': False"), std::string::npos) << header;
  ASSERT_NE(header.find("'shape': (1144, 300)"), std::string::npos) << header;
  ASSERT_EQ(bytes.size(), 10 + header_len + 1144 * 300 * sizeof(double));
  std::size_t differ = 0;
  for (Eigen::Index r = 0; r < glove.rows(); ++r)
    for (Eigen::Index c = 0; c < glove.cols(); ++c) {
      double v;
      std::memcpy(&v, bytes.data() + 10 + header_len + 8 * (r * 300 + c), sizeof v);
      differ += v != glove(r, c);
    }
  EXPECT_EQ(differ, 0u);
  // Spot values, as Python's struct.unpack('<d', ...) reads them from the
  // data block (GloVe's 5-digit text values): rows 4 and 1143.
  EXPECT_DOUBLE_EQ(glove(4, 0), 0.27204);
  EXPECT_DOUBLE_EQ(glove(4, 2), -0.1884);
  EXPECT_DOUBLE_EQ(glove(1143, 299), -0.16929);
}

TEST(PythonLiteral, ParsesNestedListsQuotesAndDicts) {
  const auto v = parse_python_literal(R"([[['exit', 'the', "door's"], ('a', 1, -2.5e1)], [], {'k': True, 'n': None},])",
                                      "test");
  ASSERT_TRUE(v.is_array());
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0][0][2], "door's");
  EXPECT_EQ(v[0][1][1], 1);
  EXPECT_DOUBLE_EQ(v[0][1][2].get<double>(), -25.0);
  EXPECT_TRUE(v[1].empty());
  EXPECT_EQ(v[2]["k"], true);
  EXPECT_TRUE(v[2]["n"].is_null());
  EXPECT_EQ(parse_python_literal(R"('it\'s \x41\n')", "t"), "it's A\n");
  EXPECT_THROW(parse_python_literal("[1, 2", "t"), InputError);
  EXPECT_THROW(parse_python_literal("[1] x", "t"), InputError);
  EXPECT_THROW(parse_python_literal("{1: 2}", "t"), InputError);
}

TEST(Codebook, RoomClassesAndObjectNamesOfTheRelease) {
  const std::string root = MIC_TEST_DATA;
  const auto rooms = room_classes(root + "/" + kRoomLabelsFile);
  EXPECT_EQ(rooms.size(), 26u);  // the distinct rooms CLIP chose over the 10,567 viewpoints
  EXPECT_TRUE(std::is_sorted(rooms.begin(), rooms.end()));
  EXPECT_NE(std::find(rooms.begin(), rooms.end(), "bedroom"), rooms.end());
  EXPECT_NE(std::find(rooms.begin(), rooms.end(), "laundryroom"), rooms.end());

  const auto book = ObjectCodebook::load(root + "/" + kObjectCodebookFile);
  // Counted here from the file: its labels (1,325 keys) as the codebook
  // normalises them (lower case, runs of '#', '_' and spaces as one space;
  // "window##frame" and two more fall onto others: 1,322), and its distinct
  // clean names in file order (1,272).
  const nlohmann::ordered_json raw = nlohmann::ordered_json::parse(read_text(root + "/" + kObjectCodebookFile));
  std::set<std::string> labels;
  std::vector<std::string> names;
  for (const auto& [label, clean] : raw.items()) {
    std::string normal;
    for (char c : label) {
      const bool gap = c == '#' || c == '_' || c == ' ';
      if (gap && !normal.empty() && normal.back() != ' ') normal += ' ';
      if (!gap) normal += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    if (!normal.empty() && normal.back() == ' ') normal.pop_back();
    labels.insert(normal);
    if (std::find(names.begin(), names.end(), clean.get<std::string>()) == names.end()) names.push_back(clean);
  }
  EXPECT_EQ(raw.size(), 1325u);
  EXPECT_EQ(book.label_count(), labels.size());
  EXPECT_EQ(labels.size(), 1322u);
  EXPECT_EQ(book.class_names(), names);
  EXPECT_EQ(names.size(), 1272u);
  EXPECT_EQ(book.class_names().front(), "picture");  // the file's order
  EXPECT_EQ(book.clean("kitchen#cabinet"), "kitchen cabinet");
  EXPECT_EQ(book.clean("Kitchen Cabinet"), "kitchen cabinet");
  EXPECT_EQ(book.clean("no#such#thing"), "no such thing");
  EXPECT_FALSE(book.contains("no#such#thing"));

  const auto objects = read_viewpoint_labels(root + "/" + kObjectLabelsFile);
  EXPECT_EQ(objects.size(), 10567u);
  const auto& first = objects.at("17DRP5sb8fy_10c252c90fa24ef3b698c6f54d984c5c");
  EXPECT_EQ(first, (std::vector<std::string>{"ceiling bedroom entry", "ceiling inset for fan", "floor room above"}));
}

TEST(Codebook, ClassNameListsAndMalformedTables) {
  const fs::path txt = scratch("classes.txt");
  std::ofstream(txt) << "kitchen\nbed room\n";
  EXPECT_EQ(read_class_names(txt.string()), (std::vector<std::string>{"kitchen", "bed room"}));
  const fs::path js = scratch("classes.json");
  std::ofstream(js) << R"(["a", "b", "c"])";
  EXPECT_EQ(read_class_names(js.string()).size(), 3u);
  const fs::path gap = scratch("gap.txt");
  std::ofstream(gap) << "a\n\nb\n";
  EXPECT_THROW(read_class_names(gap.string()), InputError);
  const fs::path bad = scratch("bad_table.json");
  std::ofstream(bad) << R"({"s_v": [1, 2]})";
  try {
    read_viewpoint_labels(bad.string());
    FAIL() << "a non-string label was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s_v"), std::string::npos) << e.what();
  }
}

TEST(DemoPool, MicSetDeduplicatesAndKeysOnSteps) {
  const fs::path p = scratch("mic_pool.json");
  std::ofstream(p) << R"(["\nStep 1: exit the bedroom\nStep 2: turn left", "\nStep 1: go up the stairs",
                         "\nStep 1: exit the bedroom\nStep 2: turn left"])";
  const DemoPool pool = load_mic_pool(p.string(), "mine.json");
  EXPECT_EQ(pool.entries_read, 3u);
  ASSERT_EQ(pool.demos.size(), 2u);
  EXPECT_EQ(pool.demos[0].key, "exit the bedroom turn left");
  EXPECT_EQ(pool.demos[0].steps, (std::vector<std::string>{"Step 1: exit the bedroom", "Step 2: turn left"}));
  EXPECT_EQ(pool.demos[1].index, 1);
  EXPECT_EQ(pool.demos[1].origin, "mic:mine.json");
}

TEST(DemoPool, RealPoolsAsPublished) {
  const std::string root = MIC_TEST_DATA;
  const DemoPool mic = load_mic_pool(root + "/" + kMicPoolFile, kMicPoolFile);
  // Counted here from the file: a list of 10,466 step texts, 4,227 distinct.
  const nlohmann::json mic_raw = mic::base::read_json(root + "/" + kMicPoolFile);
  const std::set<std::string> distinct(mic_raw.begin(), mic_raw.end());
  EXPECT_EQ(mic.entries_read, mic_raw.size());
  EXPECT_EQ(mic_raw.size(), 10466u);
  EXPECT_EQ(mic.demos.size(), distinct.size());
  EXPECT_EQ(distinct.size(), 4227u);
  EXPECT_EQ(mic.demos[0].steps.front(), "Step 1: exit the bedroom");

  const DemoPool fg = load_fgr2r_pool(root + "/" + kFgr2rPoolFile, kFgr2rPoolFile);
  // Counted here from the file: 340 episodes, 1,021 instructions; path 757
  // has four instructions but three sub-instruction lists (1 skipped); the
  // other 1,020 are distinct.
  const nlohmann::json raw = mic::base::read_json(root + "/" + kFgr2rPoolFile);
  std::size_t instructions = 0, unpaired = 0;
  std::set<std::string> keys;
  std::vector<std::string> short_paths;
  for (const auto& ep : raw) {
    const std::size_t n = ep.at("instructions").size();
    const std::size_t subs = parse_python_literal(ep.at("new_instructions").get<std::string>(), "test").size();
    instructions += n;
    if (subs < n) {
      unpaired += n - subs;
      short_paths.push_back(ep.at("path_id").dump());
    }
    for (std::size_t k = 0; k < std::min(n, subs); ++k) {
      std::string key = ep.at("instructions")[k].get<std::string>();
      key.erase(key.find_last_not_of(" \t\r\n") + 1);
      key.erase(0, key.find_first_not_of(" \t\r\n"));
      keys.insert(key);
    }
  }
  EXPECT_EQ(fg.entries_read, instructions);
  EXPECT_EQ(instructions, 1021u);
  EXPECT_EQ(fg.skipped, unpaired);
  EXPECT_EQ(short_paths, std::vector<std::string>{"757"});
  EXPECT_EQ(fg.demos.size(), keys.size());
  EXPECT_EQ(keys.size(), 1020u);
  const auto& first = fg.demos[0];
  EXPECT_EQ(first.key, "Exit the bedroom, cross the room to the left and stop near the room divider on the left,.");
  EXPECT_EQ(first.steps, (std::vector<std::string>{"Step 1: exit the bedroom", "Step 2: cross the room to the left",
                                                   "Step 3: and stop near the room divider on the left"}));
  EXPECT_NE(mic.content_hash(), fg.content_hash());
}

TEST(DemoPool, RankingBreaksTiesByPoolIndex) {
  DemoPool pool;
  for (int i = 0; i < 5; ++i) pool.demos.push_back({"k" + std::to_string(i), {"Step 1: s"}, "t:x", i});
  Eigen::VectorXd scores(5);
  scores << 0.5, std::nan(""), 0.9, 0.5, 0.9;
  const auto best = best_matches(pool, scores, 10);
  ASSERT_EQ(best.size(), 5u);
  std::vector<int> order;
  for (const auto& m : best) order.push_back(m.demo.index);
  EXPECT_EQ(order, (std::vector<int>{2, 4, 0, 3, 1}));
}

TEST(WordPiece, BasicTokenizerThenGreedyLongestMatch) {
  const fs::path vocab = scratch("vocab.txt");
  std::ofstream(vocab) << "[PAD]\n[UNK]\n[CLS]\n[SEP]\nun\n##aff\n##able\nthe\ncafe\n,\n.\nwalk\n##ing\n'\ns\n";
  const auto t = WordPieceTokenizer::load(vocab.string());
  EXPECT_EQ(t.tokenize("UNAFFABLE, the Caf\xc3\xa9."),
            (std::vector<std::string>{"un", "##aff", "##able", ",", "the", "cafe", "."}));
  EXPECT_EQ(t.tokenize("walking xyz walkingx"), (std::vector<std::string>{"walk", "##ing", "[UNK]", "[UNK]"}));
  EXPECT_EQ(t.tokenize("the's"), (std::vector<std::string>{"the", "'", "s"}));
  EXPECT_EQ(t.encode("the cafe", 16), (std::vector<std::int64_t>{2, 7, 8, 3}));
  EXPECT_EQ(t.encode("the cafe the cafe", 4), (std::vector<std::int64_t>{2, 7, 8, 3}));  // truncated, [SEP] kept
  EXPECT_EQ(t.pad_id(), 0);
  const auto cased = WordPieceTokenizer::load(vocab.string(), /*lower_case=*/false);
  EXPECT_EQ(cased.tokenize("The"), (std::vector<std::string>{"[UNK]"}));
  const fs::path no_cls = scratch("vocab_bad.txt");
  std::ofstream(no_cls) << "[PAD]\n[UNK]\n";
  EXPECT_THROW(WordPieceTokenizer::load(no_cls.string()), InputError);
}

TEST(DemoPool, Fgr2rSubInstructionsAsStringsOrWordLists) {
  const fs::path p = scratch("fgr2r_small.json");
  std::ofstream(p) << R"([{"instructions": ["Walk out. Turn left. ", "Go  up the stairs.", "Stop."],
                           "new_instructions": "[['walk out', \"turn left at the door's end\"], [['go', 'up'], ['the', 'stairs']]]"},
                          {"instructions": ["Walk out. Turn left. "], "new_instructions": "[['walk out again']]"}])";
  const DemoPool pool = load_fgr2r_pool(p.string(), "small.json");
  EXPECT_EQ(pool.entries_read, 4u);
  EXPECT_EQ(pool.skipped, 1u);       // "Stop." has no sub-instruction list
  ASSERT_EQ(pool.demos.size(), 2u);  // the repeated instruction counts once (the first)
  EXPECT_EQ(pool.demos[0].key, "Walk out. Turn left.");
  EXPECT_EQ(pool.demos[0].steps,
            (std::vector<std::string>{"Step 1: walk out", "Step 2: turn left at the door's end"}));
  EXPECT_EQ(pool.demos[1].steps, (std::vector<std::string>{"Step 1: go up", "Step 2: the stairs"}));
  EXPECT_EQ(pool.demos[1].origin, "fgr2r:small.json");
  std::ofstream(p) << R"([{"instructions": ["a"], "new_instructions": "[['a'"}])";
  try {
    load_fgr2r_pool(p.string(), "small.json");
    FAIL() << "a broken literal was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("[0].new_instructions"), std::string::npos) << e.what();
  }
}
