#include "delta/plot/gnuplot.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <fcntl.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/output_files.hpp"

extern char** environ;

namespace delta {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMissingGnuplot =
    "gnuplot not found on PATH: delta-sim plot draws with gnuplot; install it (Debian: apt-get install gnuplot-nox)";

// A private folder under the system's temporary folder, removed with everything in it.
class TemporaryFolder {
 public:
  TemporaryFolder() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/delta-sim-plot-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) throw IoError(system_reason(pattern + ": cannot create a temporary folder", errno));
    path_ = pattern;
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_whole(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string terminal_command(const ImageStyle& style) {
  const std::string size = std::to_string(style.width_px) + "," + std::to_string(style.height_px);
  switch (style.format) {
    case ImageFormat::png:
      return "set terminal pngcairo size " + size + " noenhanced font 'Sans,10' background rgb 'white'\n";
    case ImageFormat::svg:
      return "set terminal svg size " + size + " noenhanced font 'Sans,10' background rgb 'white'\n";
    case ImageFormat::pdf: {
      char inches[64];
      std::snprintf(inches, sizeof inches, "%.2fin,%.2fin", style.width_px / 100.0, style.height_px / 100.0);
      return std::string("set terminal pdfcairo size ") + inches + " noenhanced font 'Sans,10'\n";
    }
  }
  return {};
}

// Runs `gnuplot script` in `working_folder` with stdout discarded and stderr into `messages`; returns its wait status.
int run_gnuplot(const fs::path& gnuplot, const fs::path& working_folder, const fs::path& script,
                const fs::path& messages) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, working_folder.c_str());
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, messages.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  const std::string program = gnuplot.string();
  const std::string argument = script.string();
  char* argv[] = {const_cast<char*>(program.c_str()), const_cast<char*>(argument.c_str()), nullptr};
  pid_t child = 0;
  const int spawned = posix_spawn(&child, program.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned == ENOENT) throw InputError(kMissingGnuplot);
  if (spawned != 0) throw IoError(system_reason(program + ": cannot start", spawned));
  // SIGINT/SIGTERM (interrupt.hpp) end gnuplot too; the caller's temporary folder then goes.
  int status = 0;
  bool ended = false;
  while (true) {
    const pid_t done = waitpid(child, &status, WNOHANG);
    if (done == child) break;
    if (done < 0 && errno != EINTR) throw IoError(system_reason(program + ": cannot wait for it", errno));
    if (interrupt_flag().load() != 0 && !ended) {
      kill(child, SIGTERM);
      ended = true;
    }
    usleep(ended ? 1000 : 5000);
  }
  throw_if_interrupted("plot");
  return status;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r^") != std::string::npos) lines.push_back(line);
  }
  return lines;
}

}  // namespace

ImageFormat parse_image_format(const std::string& text) {
  if (text == "png") return ImageFormat::png;
  if (text == "svg") return ImageFormat::svg;
  if (text == "pdf") return ImageFormat::pdf;
  throw InputError("--format " + text + ": expected png, svg or pdf");
}

void parse_image_size(const std::string& text, ImageStyle& style) {
  int width = 0, height = 0;
  char separator = 0, rest = 0;
  const bool parsed = std::sscanf(text.c_str(), "%d%c%d%c", &width, &separator, &height, &rest) == 3 &&
                      (separator == 'x' || separator == 'X');
  if (!parsed || width < 100 || height < 100 || width > 10000 || height > 10000) {
    throw InputError("--size " + text + ": expected WxH in pixels, each 100 to 10000, e.g. 1000x750");
  }
  style.width_px = width;
  style.height_px = height;
}

std::string image_extension(ImageFormat format) {
  switch (format) {
    case ImageFormat::png: return ".png";
    case ImageFormat::svg: return ".svg";
    case ImageFormat::pdf: return ".pdf";
  }
  return {};
}

fs::path require_gnuplot() {
  fs::path gnuplot = find_gnuplot();
  if (gnuplot.empty()) throw InputError(kMissingGnuplot);
  return gnuplot;
}

fs::path find_gnuplot() {
  const char* path = std::getenv("PATH");
  std::istringstream folders(path ? path : "");
  for (std::string folder; std::getline(folders, folder, ':');) {
    if (folder.empty()) folder = ".";
    const fs::path candidate = fs::path(folder) / "gnuplot";
    struct stat info {};
    if (stat(candidate.c_str(), &info) == 0 && S_ISREG(info.st_mode) && access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return {};
}

std::string safe_file_stem(const std::string& name) {
  std::string stem;
  for (char c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                       c == '_' || c == '+' || c == '.';
    stem += plain ? c : '_';
  }
  if (stem.empty() || stem.front() == '.') stem.insert(stem.begin(), '_');
  if (stem.size() > 120) stem.resize(120);
  return stem;
}

void require_plain_script(const std::string& script) {
  // Every line of a script is a statement this code wrote, or a row of numbers in a data block:
  // a line that would run a shell command means a string reached the script unescaped (a bug).
  std::istringstream in(script);
  bool in_block = false;
  std::size_t number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (in_block) {
      in_block = line != "EOD";
      continue;
    }
    if (line.size() > 6 && line.compare(line.size() - 6, 6, "<< EOD") == 0) in_block = true;
    const std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '!') {
      throw std::logic_error("gnuplot script line " + std::to_string(number) + " is a shell command");
    }
    if (line.find('\r') != std::string::npos || line.find('\0') != std::string::npos) {
      throw std::logic_error("gnuplot script line " + std::to_string(number) + " holds a control character");
    }
  }
}

std::vector<fs::path> render_figures(const std::vector<Figure>& figures, const ImageStyle& style,
                                     const fs::path& folder) {
  const fs::path gnuplot = require_gnuplot();
  TemporaryFolder scratch;
  const std::string extension = image_extension(style.format);
  // gnuplot runs in the scratch folder and writes figure-N there: no path or name in the script.
  auto scratch_name = [&](std::size_t i) { return "figure-" + std::to_string(i) + extension; };
  std::string script = terminal_command(style);
  for (std::size_t i = 0; i < figures.size(); ++i) {
    script += "reset\nset output '" + scratch_name(i) + "'\n";
    script += figures[i].commands;
    script += "\nunset multiplot\nset output\n";
  }
  require_plain_script(script);
  const fs::path script_file = scratch.path() / "figures.gp";
  const fs::path messages_file = scratch.path() / "gnuplot.messages";
  {
    std::ofstream out(script_file, std::ios::binary);
    out << script;
    if (!out.flush()) throw IoError(system_reason(script_file.string() + ": cannot write", errno));
  }
  const int status = run_gnuplot(gnuplot, scratch.path(), script_file, messages_file);
  const std::vector<std::string> messages = lines_of(read_whole(messages_file));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string reason = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                             : "exit status " + std::to_string(WEXITSTATUS(status));
    for (const std::string& line : messages) reason += "; " + line;
    throw RunError("gnuplot failed (" + gnuplot.string() + ", " + reason + "); no figure was written");
  }
  for (const std::string& line : messages) std::fprintf(stderr, "delta-sim: gnuplot: %s\n", line.c_str());
  std::vector<NamedContent> images;
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const fs::path image = scratch.path() / scratch_name(i);
    const std::string target = safe_file_stem(figures[i].name) + extension;
    std::error_code error;
    if (fs::file_size(image, error) == 0 || error) {
      throw RunError("gnuplot made no image for " + target + "; no figure was written");
    }
    images.push_back({target, read_whole(image)});
  }
  // All or none: a full disk halfway leaves the previous figures as they were.
  return write_files_together(folder, images);
}

std::string gnuplot_string(const std::string& text) {
  // Inside '...' gnuplot knows one escape, '' for a quote, and nothing ends the string but a quote
  // or the end of the line; a string left open at the end of a line is accepted, and the next line
  // is a command (`!cmd` a shell command). visible_text leaves no byte that ends or splits a line.
  std::string out = "'";
  for (const char c : visible_text(text)) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}

std::string gnuplot_number(double value, const char* format) {
  char text[48];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

std::string stacked_panels(int panels, const std::string& title, double left, double top) {
  return "set multiplot layout " + std::to_string(panels) + ",1 title " + title + " font ',11' margins " +
         gnuplot_number(left) + ",0.97,0.105," + gnuplot_number(top) + " spacing 0,0.035\n";
}

// ---- decimation ---------------------------------------------------------------------------------

StreamingEnvelope::StreamingEnvelope(std::size_t columns, std::size_t max_rows)
    : columns_(std::max<std::size_t>(columns, 1)), max_rows_(std::max<std::size_t>(max_rows, 4)) {}

void StreamingEnvelope::add(const double* row) {
  const std::size_t values = columns_ - 1;
  if (rows_ % bucket_rows_ == 0) {  // a new fine bucket (still so after a merge: rows_ is then 2 x max_rows_ x the old size)
    if (first_.size() == 2 * max_rows_) merge_pairs();
    first_.push_back(row[0]);
    last_.push_back(row[0]);
    for (std::size_t c = 1; c <= values; ++c) extremes_.push_back({row[c], row[c], rows_, rows_});
  } else {
    last_.back() = row[0];
    Extreme* e = &extremes_[extremes_.size() - values];
    for (std::size_t c = 0; c < values; ++c, ++e) absorb(*e, {row[c + 1], row[c + 1], rows_, rows_});
  }
  ++rows_;
}

void StreamingEnvelope::absorb(Extreme& into, const Extreme& other) {
  // NaN (a gap) is kept if the whole bucket is NaN, ignored otherwise.
  if (!std::isnan(other.low) && (std::isnan(into.low) || other.low < into.low)) into.low = other.low, into.low_at = other.low_at;
  if (!std::isnan(other.high) && (std::isnan(into.high) || other.high > into.high)) into.high = other.high, into.high_at = other.high_at;
}

void StreamingEnvelope::merge_pairs() {
  const std::size_t values = columns_ - 1, buckets = first_.size();
  std::size_t out = 0;
  for (std::size_t b = 0; b < buckets; b += 2, ++out) {
    first_[out] = first_[b];
    last_[out] = last_[std::min(b + 1, buckets - 1)];
    for (std::size_t c = 0; c < values; ++c) {
      Extreme e = extremes_[b * values + c];
      if (b + 1 < buckets) absorb(e, extremes_[(b + 1) * values + c]);
      extremes_[out * values + c] = e;
    }
  }
  first_.resize(out);
  last_.resize(out);
  extremes_.resize(out * values);
  bucket_rows_ *= 2;
}

PlotData StreamingEnvelope::finish() const {
  const std::size_t values = columns_ - 1, fine = first_.size();
  PlotData data;
  data.source_rows = rows_;
  data.columns.assign(columns_, {});
  if (rows_ <= max_rows_) {  // fine buckets of one row each: the rows as they came
    for (std::size_t b = 0; b < fine; ++b) {
      data.columns[0].push_back(first_[b]);
      for (std::size_t c = 0; c < values; ++c) data.columns[c + 1].push_back(extremes_[b * values + c].low);
    }
    return data;
  }
  data.method = "the min and max of each bucket";
  const std::size_t buckets = std::min(max_rows_ / 2, fine);
  for (auto& column : data.columns) column.reserve(2 * buckets);
  for (std::size_t k = 0; k < buckets; ++k) {
    const std::size_t begin = k * fine / buckets, end = (k + 1) * fine / buckets;  // fine buckets [begin, end)
    data.columns[0].push_back(first_[begin]);
    data.columns[0].push_back(last_[end - 1]);
    for (std::size_t c = 0; c < values; ++c) {
      Extreme e = extremes_[begin * values + c];
      for (std::size_t b = begin + 1; b < end; ++b) absorb(e, extremes_[b * values + c]);
      // The extreme that comes first in the bucket is drawn first, so a slope stays a slope.
      data.columns[c + 1].push_back(e.low_at <= e.high_at ? e.low : e.high);
      data.columns[c + 1].push_back(e.low_at <= e.high_at ? e.high : e.low);
    }
  }
  return data;
}

StreamingStride::StreamingStride(std::size_t columns, std::size_t max_rows)
    : columns_(std::max<std::size_t>(columns, 1)), max_rows_(std::max<std::size_t>(max_rows, 2)), last_(columns_) {}

void StreamingStride::add(const double* row) {
  if (rows_ % stride_ == 0) {
    if (kept_.size() == 2 * max_rows_ * columns_) {  // keep every other kept row: the stride doubles
      std::size_t out = 0;
      for (std::size_t r = 0; r < 2 * max_rows_; r += 2, ++out) {
        std::copy_n(&kept_[r * columns_], columns_, &kept_[out * columns_]);
      }
      kept_.resize(out * columns_);
      stride_ *= 2;
    }
    if (rows_ % stride_ == 0) kept_.insert(kept_.end(), row, row + columns_);
  }
  std::copy_n(row, columns_, last_.begin());
  ++rows_;
}

PlotData StreamingStride::finish() const {
  PlotData data;
  data.source_rows = rows_;
  data.columns.assign(columns_, {});
  const std::size_t kept = kept_.size() / columns_;
  // Every step-th kept row, and the last row: at most max_rows in all.
  const std::size_t step = rows_ <= max_rows_ ? 1 : (kept - 1 + max_rows_ - 3) / std::max<std::size_t>(max_rows_ - 2, 1);
  if (rows_ > max_rows_) data.method = "every " + std::to_string(step * stride_) + "th sample";
  std::size_t last_row = 0;
  for (std::size_t r = 0; r < kept; r += step) {
    for (std::size_t c = 0; c < columns_; ++c) data.columns[c].push_back(kept_[r * columns_ + c]);
    last_row = r * stride_;
  }
  if (rows_ > 0 && last_row != rows_ - 1) {
    for (std::size_t c = 0; c < columns_; ++c) data.columns[c].push_back(last_[c]);
  }
  return data;
}

namespace {

template <class Decimator>
PlotData decimate_with(std::vector<std::vector<double>> columns, std::size_t max_rows) {
  PlotData data;
  data.source_rows = columns.empty() ? 0 : columns.front().size();
  if (data.source_rows <= max_rows || columns.empty()) {
    data.columns = std::move(columns);
    return data;
  }
  Decimator decimator(columns.size(), max_rows);
  std::vector<double> row(columns.size());
  for (std::size_t r = 0; r < data.source_rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) row[c] = columns[c][r];
    decimator.add(row.data());
  }
  return decimator.finish();
}

}  // namespace

PlotData decimate_envelope(std::vector<std::vector<double>> columns, std::size_t max_rows) {
  return decimate_with<StreamingEnvelope>(std::move(columns), max_rows);
}

PlotData decimate_stride(std::vector<std::vector<double>> columns, std::size_t max_rows) {
  return decimate_with<StreamingStride>(std::move(columns), max_rows);
}

void append_data_block(std::string& script, const std::string& name, const PlotData& data) {
  script += "$" + name + " << EOD\n";
  char number[32];
  for (std::size_t row = 0; row < data.rows(); ++row) {
    for (std::size_t c = 0; c < data.columns.size(); ++c) {
      const double v = data.columns[c][row];
      if (std::isfinite(v)) {
        std::snprintf(number, sizeof number, "%.10g", v);
      } else {
        std::snprintf(number, sizeof number, "NaN");
      }
      if (c) script += ' ';
      script += number;
    }
    script += '\n';
  }
  script += "EOD\n";
}

std::string series_colour(std::size_t i) {
  static const char* colours[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000"};
  return gnuplot_string(colours[i % (sizeof colours / sizeof colours[0])]);
}

std::string corner_note(const std::vector<std::string>& notes) {
  std::string text;
  for (const std::string& note : notes) {
    if (note.empty()) continue;
    text += (text.empty() ? "" : "; ") + note;
  }
  if (text.empty()) return {};
  // A single plot keeps a strip below its x label for the note (multiplots place their panels above it).
  return "set bmargin 5\nset label 999 " + gnuplot_string(text) +
         " at screen 0.995, screen 0.012 right font ',8' textcolor rgb '#777777'\n";
}

std::string decimation_note(const PlotData& data) {
  if (!data.decimated()) return {};
  return "decimated for drawing: " + std::to_string(data.rows()) + " points for " + std::to_string(data.source_rows) +
         " samples (" + data.method + ")";
}

}  // namespace delta
