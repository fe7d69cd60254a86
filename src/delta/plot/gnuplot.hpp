#pragma once
// Drawing with gnuplot (Debian gnuplot-nox), run as a child process on a script that carries its
// own data (inline data blocks): figures as a list of {file name, commands}, rendered together by
// one gnuplot process into a private temporary folder, then written into the output folder.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace delta {

enum class ImageFormat { png, svg, pdf, eps };

/// A figure's title: the default that names it, none (a paper puts it in the caption), or the user's.
enum class TitleMode { automatic, none, custom };

/// How the images are made. A size is in pixels (`physical` false: png and svg count 72 px to the
/// inch, as gnuplot's cairo and svg terminals do, pdf and eps 100 px to the inch) or in inches.
/// Every length in a figure (margins, tic spacing, key and note fonts) follows the canvas and the
/// font, so a figure keeps its layout at any size.
struct ImageStyle {
  ImageFormat format = ImageFormat::png;
  bool physical = false;
  double width = 1000, height = 750;  // pixels, or inches; height 0: each figure's own aspect
  int dpi = 300;                       // png at a physical size
  std::string font_face = "Sans";      // a fontconfig family ("Latin Modern Roman" for LaTeX papers)
  double font_pt = 0;                  // 0: 10 pt at a pixel size, 9 pt at a physical one
  TitleMode title = TitleMode::automatic;
  std::string title_text;              // TitleMode::custom; gnuplot enhanced text (K_p, {/Symbol q})
  bool keep_script = false;            // write <name>.gp and <name>.dat beside each image
};

/// "png" | "svg" | "pdf" | "eps"; InputError "--format X: expected png, svg, pdf or eps" otherwise.
ImageFormat parse_image_format(const std::string& text);
/// "WxH" in pixels (each 100..10000), or a physical size "3.5in", "3.5in,2.6in", "8.9cmx6.5cm"
/// (each 1 to 50 cm; a width alone leaves each figure its own aspect). InputError naming the forms.
void parse_image_size(const std::string& text, ImageStyle& style);
/// "FACE", "FACE,PT" or ",PT" (PT 4..40); InputError otherwise.
void parse_image_font(const std::string& text, ImageStyle& style);
/// --dpi: 50..2400.
void parse_image_dpi(int dpi, ImageStyle& style);
/// ".png", ".svg", ".pdf", ".eps".
std::string image_extension(ImageFormat format);

/// One image: its file name without extension, its default title (our own text, gnuplot enhanced
/// markup allowed), its height over width when the user gives a width alone, and the gnuplot
/// commands that draw it. The commands run after `reset`, the terminal, and these variables:
///   W, H   the canvas [pt];   FS  the font size [pt];   TITLE  the title ('' for none), TL 1 or 0
///   cw(n)  n character widths as a fraction of W;  lh(n)  n text lines as a fraction of H
///   SMALL, NOTE, BIG  font strings (',7.6') for keys, corner notes and titles
///   step_y(span, frac)  a tic step for a span of values on frac of H (tics >= 2 lines apart)
///   step_x(span, frac, chars)  the same along frac of W for labels of `chars` characters
/// Data blocks named in one figure may be used by a later one (gnuplot keeps them across reset).
struct Figure {
  std::string name;
  std::string title;
  std::string commands;
  double aspect = 0.75;
};

/// Renders every figure with one gnuplot process and writes `<name><extension>` into `folder`
/// (created if needed; the set replaced together, under the folder's lock: all new or all as before).
/// Names are made safe with safe_file_stem. Returns the files written, in order. InputError when gnuplot is not on PATH (naming the package); RunError when
/// gnuplot fails (with its first message). gnuplot's warnings go to stderr, prefixed.
std::vector<std::filesystem::path> render_figures(const std::vector<Figure>& figures, const ImageStyle& style,
                                                  const std::filesystem::path& folder);

/// `name` as a file name stem that is safe anywhere: letters, digits and - _ + . kept, every other
/// byte '_', never empty, never starting with a dot, at most 120 bytes ("sweep-../x" -> "sweep-.._x").
std::string safe_file_stem(const std::string& name);

/// std::logic_error if a line of `script` outside its data blocks would run a shell command (starts
/// with `!`) or holds a carriage return or NUL: what an unescaped string would make. Run on every
/// script before gnuplot sees it.
void require_plain_script(const std::string& script);

/// The executable gnuplot found on PATH, or an empty path.
std::filesystem::path find_gnuplot();
/// find_gnuplot(), or InputError naming the package when it is not there.
std::filesystem::path require_gnuplot();

// ---- writing scripts ----------------------------------------------------------------------------

/// `text` as a gnuplot single-quoted string ('it''s'), safe for any bytes: the one way data enter a
/// script. Control characters become visible escapes (a newline the two characters \n), bytes that
/// are not UTF-8 become U+FFFD; the result is always one token on one line.
std::string gnuplot_string(const std::string& text);

/// A number for a script or a label, printf-formatted.
std::string gnuplot_number(double value, const char* format = "%.6g");

/// `set multiplot` of `panels` panels stacked in one column sharing the time axis, under TITLE,
/// `left_chars` character widths left for the y tic labels and label, room below for the time axis,
/// and `extra_top_lines` lines under the title (for a key in a row).
std::string stacked_panels(int panels, double left_chars, double extra_top_lines = 0);

/// The top edge of a figure's panels as a gnuplot expression: below the title when there is one.
std::string panels_top();

/// `set ?tics STEP` for values spanning [low, high] on `fraction` (a gnuplot expression) of the
/// height (which "y") or width ("x", labels of `chars` characters): no more tics than fit.
std::string fitted_tics(const char* which, double low, double high, const std::string& fraction, int chars = 5);

/// The range and tics of an axis whose values span [low, high]: autoscaled, unless they span less
/// than `floor` (a channel that does not move: its round-off, or one value): then the range is
/// the values' middle ± floor with one tic at the middle, so that the figure shows it still and
/// gnuplot has no empty range to warn of. A range set before for another panel is undone either way.
std::string fitted_axis(const char* which, double low, double high, const std::string& fraction, double floor, int chars = 5);

/// A key drawn as coloured words in rows of up to three across the whole image, its first row's
/// centre at `top` (a gnuplot expression of the screen height): one key for the panels of a
/// multiplot, whatever a panel's width. Entries are {text (a gnuplot string), colour (series_colour)};
/// labels 900 and up.
std::string text_key(const std::vector<std::pair<std::string, std::string>>& entries, const std::string& top,
                     std::size_t per_row = 3);
/// Its height in lines.
int text_key_rows(std::size_t entries, std::size_t per_row = 3);

/// A string of data (a file or folder name, a --set value) for a title or key: gnuplot_string
/// with `noenhanced`, so '_' and '^' are drawn as they are.
std::string plain_text(const std::string& text);

/// Columns of equal length, drawn against the first.
struct PlotData {
  std::vector<std::vector<double>> columns;
  std::size_t source_rows = 0;  // rows before decimation
  std::string method;           // how it was decimated, for the figure's note
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  bool decimated() const { return rows() < source_rows; }
};

/// decimate_envelope for rows that arrive one at a time (a log of any length, read once): memory
/// is bounded by `max_rows` whatever the number of rows. Up to 2 x max_rows fine buckets are kept
/// (doubling their size when full); finish() gathers them into max_rows / 2 buckets.
class StreamingEnvelope {
 public:
  StreamingEnvelope(std::size_t columns, std::size_t max_rows);
  /// One row of `columns` numbers, column 0 the abscissa (non-decreasing).
  void add(const double* row);
  std::size_t rows() const { return rows_; }
  PlotData finish() const;

 private:
  struct Extreme {
    double low, high;             // NaN when every value in the bucket is NaN
    std::size_t low_at, high_at;  // rows where they are
  };
  /// `other`'s extremes into `into` (the bucket they make together).
  static void absorb(Extreme& into, const Extreme& other);
  void merge_pairs();
  std::size_t columns_, max_rows_;
  std::size_t bucket_rows_ = 1;     // rows per fine bucket (a power of 2)
  std::size_t rows_ = 0;
  std::vector<double> first_, last_;  // abscissa of each fine bucket's first and last row
  std::vector<Extreme> extremes_;     // [bucket * (columns - 1) + column - 1]
};

/// decimate_stride for rows that arrive one at a time: every k-th row and the last, k a power of
/// 2 times a whole number, in memory bounded by `max_rows`.
class StreamingStride {
 public:
  StreamingStride(std::size_t columns, std::size_t max_rows);
  void add(const double* row);
  PlotData finish() const;

 private:
  std::size_t columns_, max_rows_;
  std::size_t stride_ = 1, rows_ = 0;
  std::vector<double> kept_;   // rows i with i % stride_ == 0, row after row
  std::vector<double> last_;   // the last row seen
};

/// At most about `max_rows` rows that keep the look of every column plotted against column 0:
/// the rows are cut into buckets, and each bucket gives two rows, at its first and last abscissa,
/// holding each column's minimum and then its maximum over the bucket (so peaks and the envelope
/// survive). Data with no more than `max_rows` rows are returned as they are.
PlotData decimate_envelope(std::vector<std::vector<double>> columns, std::size_t max_rows);
/// Every k-th row (and the last), for curves whose columns must stay paired (a path y(z)).
PlotData decimate_stride(std::vector<std::vector<double>> columns, std::size_t max_rows);

/// Appends `$name << EOD` … `EOD`, the numbers at 10 significant digits; NaN as "NaN" (a gap).
void append_data_block(std::string& script, const std::string& name, const PlotData& data);

/// Colour of series i (colour-blind-safe, cycling), as a gnuplot `rgb` string.
std::string series_colour(std::size_t i);

/// `set label` commands for a small grey note in the lower right corner of the image (empty
/// notes skipped, several joined by "; ").
std::string corner_note(const std::vector<std::string>& notes);

/// The corner note "drawn from N of M samples (min/max per bucket)", or nothing.
std::string decimation_note(const PlotData& data);

}  // namespace delta
