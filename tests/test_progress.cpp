// Progress reports: their text, and when they are written, on a fake clock.
#include <nlohmann/json.hpp>

#include "cli/progress.hpp"
#include "test_util.hpp"

using namespace morphcl;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t k = 0; k < text.size(); ++k)
    if (text[k] == '\n') {
      lines.push_back(text.substr(start, k - start));
      start = k + 1;
    }
  return lines;
}

}  // namespace

TEST_CASE("progress: durations read M:SS and H:MM:SS", "[progress]") {
  CHECK(format_duration(0) == "0:00");
  CHECK(format_duration(4.4) == "0:04");
  CHECK(format_duration(59.6) == "1:00");
  CHECK(format_duration(3725) == "1:02:05");
  CHECK(format_duration(-1) == "?");
  CHECK(format_duration(std::numeric_limits<double>::infinity()) == "?");
}

TEST_CASE("progress: the text of each mode", "[progress]") {
  // 12 of 24 frames in 4 s: 3 frames/s, 12 frames left: 4 s.
  CHECK(format_progress(ProgressMode::plain, 12, 24, 4.0) == "morphcl: 12/24 frames (50%), 3 frames/s, ETA 0:04");
  CHECK(format_progress(ProgressMode::bar, 12, 24, 4.0) == "[##########..........] 12/24 frames  3 frames/s  ETA 0:04");
  CHECK(format_progress(ProgressMode::bar, 3, 100, 1.0) ==
        "[....................]   3/100 frames  3 frames/s  ETA 0:32");
  CHECK(format_progress(ProgressMode::plain, 5000, 5000, 0.25) ==
        "morphcl: 5000/5000 frames (100%), 20000 frames/s, ETA 0:00");
  CHECK(format_progress(ProgressMode::plain, 0, 10, 0.0) == "morphcl: 0/10 frames (0%), 0 frames/s, ETA ?");
  const auto j = nlohmann::json::parse(format_progress(ProgressMode::json, 12, 24, 4.0));
  CHECK(j.at("frames_done") == 12);
  CHECK(j.at("frames_total") == 24);
  CHECK(j.at("fps").get<double>() == Approx(3.0));
  CHECK(j.at("eta_s").get<double>() == Approx(4.0));
  CHECK(nlohmann::json::parse(format_progress(ProgressMode::json, 0, 24, 0.0)).at("eta_s").is_null());
  CHECK(format_progress(ProgressMode::none, 1, 2, 1.0).empty());
}

TEST_CASE("progress: plain lines at most every 2 s, and always a last one", "[progress]") {
  double now = 0;
  std::string out;
  Progress progress(
      ProgressMode::plain, 10, [&](const std::string& s) { out += s; }, [&] { return now; });
  for (int done = 1; done <= 10; ++done) {
    now = 0.7 * done;  // 0.7, 1.4, 2.1 (report), 2.8, 3.5, 4.2 (report), 4.9, 5.6, 6.3 (report), 7.0
    progress.update(done);
  }
  progress.finish();
  progress.finish();  // a second finish writes nothing
  const auto lines = lines_of(out);
  REQUIRE(lines.size() == 4);
  CHECK(lines[0].rfind("morphcl: 3/10 frames (30%)", 0) == 0);
  CHECK(lines[1].rfind("morphcl: 6/10 frames (60%)", 0) == 0);
  CHECK(lines[2].rfind("morphcl: 9/10 frames (90%)", 0) == 0);
  CHECK(lines[3] == "morphcl: 10/10 frames (100%), 1.43 frames/s, ETA 0:00");
}

TEST_CASE("progress: one JSON object per line, the last one complete", "[progress]") {
  double now = 0;
  std::string out;
  Progress progress(
      ProgressMode::json, 17, [&](const std::string& s) { out += s; }, [&] { return now; });
  for (int block = 1; block <= 17; block += 4) {
    now += 1.5;
    progress.update(block);
  }
  now = 10;
  progress.update(17);  // 3 s after the last report
  progress.finish();
  const auto lines = lines_of(out);
  REQUIRE(lines.size() >= 2);
  long previous = -1;
  for (const auto& line : lines) {
    INFO(line);
    const auto j = nlohmann::json::parse(line);
    CHECK(j.at("frames_total") == 17);
    CHECK(j.at("frames_done").get<long>() >= previous);
    previous = j.at("frames_done").get<long>();
  }
  const auto last = nlohmann::json::parse(lines.back());
  CHECK(last.at("frames_done") == 17);
  CHECK(last.at("fps").get<double>() == Approx(1.7));
  CHECK(last.at("eta_s").get<double>() == 0);
}

TEST_CASE("progress: the bar redraws in place and ends its line", "[progress]") {
  double now = 0;
  std::string out;
  Progress progress(
      ProgressMode::bar, 4, [&](const std::string& s) { out += s; }, [&] { return now; });
  for (int done = 1; done <= 4; ++done) {
    now += 0.06;  // reports every other update: at most one per 0.1 s
    progress.update(done);
  }
  progress.finish();
  CHECK(std::count(out.begin(), out.end(), '\r') == 3);  // 2 updates and the last report
  CHECK(std::count(out.begin(), out.end(), '\n') == 1);
  CHECK(out.back() == '\n');
  CHECK(out.find("[####################] 4/4 frames") != std::string::npos);
}

TEST_CASE("progress: without always_final a short run says nothing, a long one ends with a last line", "[progress]") {
  double now = 0;
  std::string out;
  {
    Progress progress(
        ProgressMode::plain, 4, [&](const std::string& s) { out += s; }, [&] { return now; }, false);
    now = 1.0;
    progress.update(4);
    progress.finish();
  }
  CHECK(out.empty());
  Progress progress(
      ProgressMode::plain, 4, [&](const std::string& s) { out += s; }, [&] { return now; }, false);
  now = 3.5;
  progress.update(2);
  now = 4.0;
  progress.update(4);
  progress.finish();
  const auto lines = lines_of(out);
  REQUIRE(lines.size() == 2);
  CHECK(lines[0].rfind("morphcl: 2/4 frames (50%)", 0) == 0);
  CHECK(lines[1].rfind("morphcl: 4/4 frames (100%)", 0) == 0);
}

TEST_CASE("progress: none writes nothing, and modes parse", "[progress]") {
  std::string out;
  Progress progress(
      ProgressMode::none, 4, [&](const std::string& s) { out += s; }, [] { return 100.0; });
  progress.update(4);
  progress.finish();
  CHECK(out.empty());
  CHECK(parse_progress_mode("auto", true) == ProgressMode::bar);
  CHECK(parse_progress_mode("auto", false) == ProgressMode::plain);
  CHECK(parse_progress_mode("json", true) == ProgressMode::json);
  morphcl_test::require_error([] { parse_progress_mode("loud", false); }, Exit::usage, {"--progress loud"});
}
