#pragma once
// Drawing with gnuplot (Debian gnuplot-nox), run as a child process on a script that carries its
// own data (inline data blocks): figures as a list of {file name, commands}, rendered together by
// one gnuplot process into a private temporary folder, then written into the output folder.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace delta {

enum class ImageFormat { png, svg, pdf };

struct ImageStyle {
  ImageFormat format = ImageFormat::png;
  int width_px = 1000;   // pdf: 100 px to the inch
  int height_px = 750;
};

/// "png" | "svg" | "pdf"; InputError "--format X: expected png, svg or pdf" otherwise.
ImageFormat parse_image_format(const std::string& text);
/// "WxH" in pixels, each 100..10000; InputError "--size X: expected WxH in pixels, e.g. 1000x750".
void parse_image_size(const std::string& text, ImageStyle& style);
/// ".png", ".svg", ".pdf".
std::string image_extension(ImageFormat format);

/// One image: its file name without extension and the gnuplot commands that draw it (after the
/// terminal and output are set, and `reset`). Data blocks named in one figure must not be
/// reused by another.
struct Figure {
  std::string name;
  std::string commands;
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

/// `set multiplot` of `panels` panels stacked in one column sharing the time axis, under `title`
/// (a gnuplot string), the panels inside [left, right] × [bottom, top] of the image.
std::string stacked_panels(int panels, const std::string& title, double left, double top);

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
