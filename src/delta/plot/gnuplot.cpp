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
#include <optional>
#include <cctype>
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

// The canvas of a figure [pt] and its font [pt].
struct Canvas {
  double width_pt, height_pt, font_pt;
};

Canvas canvas_of(const ImageStyle& style, double aspect) {
  const bool vector = style.format == ImageFormat::pdf || style.format == ImageFormat::eps;
  const double points_per_unit = style.physical ? 72.0 : vector ? 0.72 : 1.0;
  const double width = style.width * points_per_unit;
  const double height = style.height > 0 ? style.height * points_per_unit : width * aspect;
  return {width, height, style.font_pt > 0 ? style.font_pt : style.physical ? 9.0 : 10.0};
}

std::string terminal_command(const ImageStyle& style, const Canvas& canvas) {
  const std::string font = " enhanced font " + gnuplot_string(style.font_face + "," + gnuplot_number(canvas.font_pt, "%g"));
  const std::string inches = gnuplot_number(canvas.width_pt / 72, "%.4g") + "in," + gnuplot_number(canvas.height_pt / 72, "%.4g") + "in";
  switch (style.format) {
    case ImageFormat::png: {
      // pngcairo draws at 72 px to the inch; at a physical size it draws at --dpi, every font,
      // line and point scaled with it.
      const double scale = style.physical ? style.dpi / 72.0 : 1.0;
      const std::string size = std::to_string(static_cast<long>(std::lround(canvas.width_pt * scale))) + "," +
                               std::to_string(static_cast<long>(std::lround(canvas.height_pt * scale)));
      std::string scaled;
      if (style.physical) {
        const std::string factor = gnuplot_number(scale, "%.6g");
        scaled = " fontscale " + factor + " linewidth " + factor + " pointscale " + factor;
      }
      return "set terminal pngcairo size " + size + font + scaled + " background rgb 'white'\n";
    }
    case ImageFormat::svg:
      return "set terminal svg size " + std::to_string(static_cast<long>(std::lround(canvas.width_pt))) + "," +
             std::to_string(static_cast<long>(std::lround(canvas.height_pt))) + font + " background rgb 'white'\n";
    // pdfcairo and epscairo draw fonts at half their size and lines 0.5 pt wide unless told:
    // fontscale 1 makes a 9 pt font 9 pt, linewidth 2 makes a line of width 1 one point, as in PNG.
    case ImageFormat::pdf: return "set terminal pdfcairo size " + inches + font + " fontscale 1 linewidth 2\n";
    case ImageFormat::eps: return "set terminal epscairo size " + inches + font + " fontscale 1 linewidth 2\n";
  }
  return {};
}

// What every figure's commands may use (gnuplot.hpp, Figure), after the terminal and the output.
std::string figure_variables(const ImageStyle& style, const Figure& figure, const Canvas& canvas) {
  std::string title;
  if (style.title == TitleMode::automatic) title = figure.title;
  if (style.title == TitleMode::custom) title = style.title_text;
  std::string s = "W = " + gnuplot_number(canvas.width_pt, "%.6g") + "; H = " + gnuplot_number(canvas.height_pt, "%.6g") +
                  "; FS = " + gnuplot_number(canvas.font_pt, "%g") + "\n";
  s += "TITLE = " + gnuplot_string(title) + "; TL = " + (title.empty() ? "0" : "1") + "\n";
  s += "cw(n) = n*0.6*FS/W\nlh(n) = n*1.3*FS/H\n";
  s += "SMALL = sprintf(',%g', 0.85*FS); NOTE = sprintf(',%g', 0.72*FS); BIG = sprintf(',%g', 1.1*FS)\n";
  s += "nice(s) = (nice_p = 10**floor(log10(s)), nice_f = s/nice_p, "
       "(nice_f <= 1 ? 1 : nice_f <= 2 ? 2 : nice_f <= 2.5 ? 2.5 : nice_f <= 5 ? 5 : 10)*nice_p)\n";
  s += "step_y(span, frac) = nice(span/(frac*H/(2.4*1.3*FS) > 1 ? frac*H/(2.4*1.3*FS) : 1))\n";
  s += "step_x(span, frac, chars) = nice(span/(frac*W/((chars+2)*0.6*FS) > 1 ? frac*W/((chars+2)*0.6*FS) : 1))\n";
  return s;
}

// A script's data blocks ($name << EOD ... EOD), taken out of it: `commands` keeps the rest.
struct SplitScript {
  std::string commands;
  std::vector<std::pair<std::string, std::string>> blocks;  // name ("$run0"), the block's lines
};

SplitScript split_blocks(const std::string& script) {
  SplitScript split;
  std::istringstream in(script);
  std::string* block = nullptr;
  for (std::string line; std::getline(in, line);) {
    if (block) {
      *block += line + "\n";
      if (line == "EOD") block = nullptr;
      continue;
    }
    const std::size_t marker = line.find(" << EOD");
    if (!line.empty() && line[0] == '$' && marker != std::string::npos && marker + 7 == line.size()) {
      split.blocks.push_back({line.substr(0, marker), line + "\n"});
      block = &split.blocks.back().second;
      continue;
    }
    split.commands += line + "\n";
  }
  return split;
}

// True when `commands` names the data block `name` ("$run1", not "$run10").
bool uses_block(const std::string& commands, const std::string& name) {
  for (std::size_t at = commands.find(name); at != std::string::npos; at = commands.find(name, at + 1)) {
    const std::size_t end = at + name.size();
    if (end == commands.size() || !(std::isalnum(static_cast<unsigned char>(commands[end])) || commands[end] == '_')) return true;
  }
  return false;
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
  if (text == "eps") return ImageFormat::eps;
  throw InputError("--format " + text + ": expected png, svg, pdf or eps");
}

namespace {

// "3.5in" or "8.9cm" as inches, 1 to 50 cm; nullopt when it is not that.
std::optional<double> physical_length(const std::string& text) {
  if (text.size() < 3) return std::nullopt;
  const std::string unit = text.substr(text.size() - 2);
  if (unit != "in" && unit != "cm") return std::nullopt;
  const std::string number = text.substr(0, text.size() - 2);
  char* end = nullptr;
  const double value = std::strtod(number.c_str(), &end);
  if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(value)) return std::nullopt;
  const double inches = unit == "in" ? value : value / 2.54;
  if (inches < 1 / 2.54 || inches > 50 / 2.54) return std::nullopt;
  return inches;
}

}  // namespace

void parse_image_size(const std::string& text, ImageStyle& style) {
  const std::string expected = "--size " + text +
                               ": expected WxH in pixels (each 100 to 10000, e.g. 1000x750), or a width and height in "
                               "in or cm (each 1 to 50 cm, e.g. 3.5in,2.6in or 8.9cm), a width alone keeping each figure's shape";
  // "W,H", or "WinxHin" / "WcmxHcm": the x after a unit.
  std::string first = text, second;
  bool separated = false;
  if (const std::size_t comma = text.find(','); comma != std::string::npos) {
    first = text.substr(0, comma), second = text.substr(comma + 1), separated = true;
  } else {
    for (const char* unit : {"inx", "cmx", "inX", "cmX"}) {
      const std::size_t at = text.find(unit);
      if (at != std::string::npos) first = text.substr(0, at + 2), second = text.substr(at + 3), separated = true;
    }
  }
  if (const std::optional<double> width = physical_length(first)) {
    const std::optional<double> height = second.empty() ? std::optional<double>(0.0) : physical_length(second);
    if (!height || (separated && second.empty())) throw InputError(expected);
    style.physical = true;
    style.width = *width;
    style.height = *height;
    return;
  }
  int width = 0, height = 0;
  char separator = 0, rest = 0;
  const bool parsed = std::sscanf(text.c_str(), "%d%c%d%c", &width, &separator, &height, &rest) == 3 &&
                      (separator == 'x' || separator == 'X');
  if (!parsed || width < 100 || height < 100 || width > 10000 || height > 10000) throw InputError(expected);
  style.physical = false;
  style.width = width;
  style.height = height;
}

void parse_image_font(const std::string& text, ImageStyle& style) {
  const std::string expected = "--font " + text + ": expected FACE, FACE,PT or ,PT (a fontconfig family, a size of 4 to 40 pt), "
                               "e.g. 'Latin Modern Roman,9'";
  const std::size_t comma = text.find(',');
  const std::string face = text.substr(0, comma);
  for (const char c : face) {
    if (static_cast<unsigned char>(c) < 0x20 || c == '\'' || c == '"' || c == '\\') throw InputError(expected);
  }
  if (comma != std::string::npos) {
    const std::string size = text.substr(comma + 1);
    char* end = nullptr;
    const double pt = std::strtod(size.c_str(), &end);
    if (size.empty() || end != size.c_str() + size.size() || !(pt >= 4 && pt <= 40)) throw InputError(expected);
    style.font_pt = pt;
  }
  if (!face.empty()) style.font_face = face;
  if (face.empty() && comma == std::string::npos) throw InputError(expected);
}

void parse_image_dpi(int dpi, ImageStyle& style) {
  if (dpi < 50 || dpi > 2400) throw InputError("--dpi " + std::to_string(dpi) + ": expected 50 to 2400 dots per inch");
  style.dpi = dpi;
}

std::string image_extension(ImageFormat format) {
  switch (format) {
    case ImageFormat::png: return ".png";
    case ImageFormat::svg: return ".svg";
    case ImageFormat::pdf: return ".pdf";
    case ImageFormat::eps: return ".eps";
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
  std::string script;
  std::vector<NamedContent> kept;  // --keep-script: <name>.gp and <name>.dat per figure
  std::vector<std::pair<std::string, std::string>> blocks;  // every data block so far
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const Canvas canvas = canvas_of(style, figures[i].aspect);
    const std::string setup = terminal_command(style, canvas);
    const std::string variables = figure_variables(style, figures[i], canvas);
    script += "reset\n" + setup + "set output '" + scratch_name(i) + "'\n" + variables;
    script += figures[i].commands;
    script += "\nunset multiplot\nset output\n";
    if (!style.keep_script) continue;
    SplitScript split = split_blocks(figures[i].commands);
    blocks.insert(blocks.end(), split.blocks.begin(), split.blocks.end());
    const std::string stem = safe_file_stem(figures[i].name);
    std::string data = "# " + stem + ".dat: the data " + stem + ".gp draws, as gnuplot data blocks\n";
    for (const auto& [name, lines] : blocks) {
      if (uses_block(split.commands, name)) data += lines;
    }
    std::string kept_script = "# " + stem + ".gp: drawn by delta-sim plot. Edit it and redraw " + stem + extension +
                              " in this folder with\n#   gnuplot " + stem + ".gp\n# The size, font and title are the variables below.\n";
    kept_script += "load " + gnuplot_string(stem + ".dat") + "\nreset\n" + setup + "set output " +
                   gnuplot_string(stem + extension) + "\n" + variables + split.commands + "\nunset multiplot\nset output\n";
    require_plain_script(kept_script);
    require_plain_script(data);
    kept.push_back({stem + ".gp", kept_script});
    kept.push_back({stem + ".dat", data});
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
  // What gnuplot says of a script that worked (an autoscaled range it widened) is not the user's
  // business: it is shown only when gnuplot fails (above).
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
  const std::size_t image_count = images.size();
  images.insert(images.end(), kept.begin(), kept.end());
  // All or none: a full disk halfway leaves the previous figures as they were.
  std::vector<fs::path> written = write_files_together(folder, images);
  written.resize(std::min(written.size(), image_count));  // the images; the kept scripts are beside them
  return written;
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

std::string panels_top() { return "1-lh(TL*2+0.6)"; }

std::string stacked_panels(int panels, double left_chars, double extra_top_lines) {
  return "set multiplot layout " + std::to_string(panels) + ",1 title TITLE font BIG margins cw(" + gnuplot_number(left_chars) +
         "),1-cw(2.5),lh(4.4)," + panels_top() + "-lh(" + gnuplot_number(extra_top_lines) + ") spacing 0,lh(1.1)\n";
}

std::string fitted_tics(const char* which, double low, double high, const std::string& fraction, int chars) {
  const double span = high - low;
  if (!std::isfinite(span) || !(span > 0)) return std::string("set ") + which + "tics autofreq\n";
  const std::string step = which[0] == 'x' ? "step_x(" + gnuplot_number(span, "%.10g") + ", " + fraction + ", " + std::to_string(chars) + ")"
                                           : "step_y(" + gnuplot_number(span, "%.10g") + ", " + fraction + ")";
  return std::string("set ") + which + "tics " + step + "\n";
}

std::string fitted_axis(const char* which, double low, double high, const std::string& fraction, double floor, int chars) {
  const std::string range = std::string("set ") + which + "range ";
  if (!std::isfinite(low) || !std::isfinite(high)) return range + "[*:*]\n" + fitted_tics(which, low, high, fraction, chars);
  if (high - low >= floor) return range + "[*:*]\n" + fitted_tics(which, low, high, fraction, chars);
  const double middle = 0.5 * (low + high);
  const double from = middle - floor, to = middle + floor;
  // One tic, at the value: a still channel reads as such, and its label is as narrow as the value
  // (tics at ±floor would widen the margin past its axis label).
  return range + "[" + gnuplot_number(from, "%.10g") + ":" + gnuplot_number(to, "%.10g") + "]\n" + "set " + which + "tics (" +
         gnuplot_number(middle + 0.0, "%.4g") + ")\n";
}

int text_key_rows(std::size_t entries, std::size_t per_row) {
  per_row = std::max<std::size_t>(per_row, 1);
  return static_cast<int>((entries + per_row - 1) / per_row);
}

std::string text_key(const std::vector<std::pair<std::string, std::string>>& entries, const std::string& top,
                     std::size_t row_size) {
  std::string s;
  const std::size_t per_row = std::min<std::size_t>(std::max<std::size_t>(row_size, 1), std::max<std::size_t>(entries.size(), 1));
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const std::size_t row = i / per_row, column = i % per_row;
    const std::size_t in_row = std::min(per_row, entries.size() - row * per_row);
    s += "set label " + std::to_string(900 + i) + " " + entries[i].first + " at screen " +
         gnuplot_number((static_cast<double>(column) + 0.5) / static_cast<double>(in_row)) + ", screen " + top + "-lh(" +
         std::to_string(row) + ") center font SMALL textcolor rgb " + entries[i].second + " front\n";
  }
  return s;
}

std::string plain_text(const std::string& text) { return gnuplot_string(text) + " noenhanced"; }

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
  return "set bmargin 5\nset label 999 " + plain_text(text) +
         " at screen 1-cw(0.5), screen lh(0.5) right font NOTE textcolor rgb '#777777'\n";
}

std::string decimation_note(const PlotData& data) {
  if (!data.decimated()) return {};
  return "decimated for drawing: " + std::to_string(data.rows()) + " points for " + std::to_string(data.source_rows) +
         " samples (" + data.method + ")";
}

}  // namespace delta
