#include "image/ContactSheet.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace simulcap {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.35;
constexpr int kCaptionHeight = 14;
constexpr int kTitleHeight = 18;
const cv::Scalar kBackground(40, 40, 40);
const cv::Scalar kEmptyCell(90, 90, 90);
const cv::Scalar kText(255, 255, 255);

/// @brief Draws @p text at @p origin, cut with "..." to fit @p maxWidth pixels.
void drawText(cv::Mat& canvas, std::string text, cv::Point origin, int maxWidth) {
  int baseline = 0;
  while (text.size() > 3 &&
         cv::getTextSize(text, kFont, kFontScale, 1, &baseline).width > maxWidth) {
    text = text.substr(0, text.size() - 4) + "...";
  }
  cv::putText(canvas, text, origin, kFont, kFontScale, kText, 1, cv::LINE_AA);
}

/// @brief @p image scaled to fit @p box (aspect kept), as CV_8UC3.
cv::Mat thumbnail(const cv::Mat& image, cv::Size box, bool nearest) {
  cv::Mat bgr;
  if (image.type() == CV_8UC1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.type() == CV_8UC3) {
    bgr = image;
  } else {
    throw std::invalid_argument("composeContactSheet: cells must be 8-bit with 1 or 3 channels");
  }
  const double s = std::min(static_cast<double>(box.width) / bgr.cols,
                            static_cast<double>(box.height) / bgr.rows);
  const cv::Size size(std::max(1, static_cast<int>(bgr.cols * s)),
                      std::max(1, static_cast<int>(bgr.rows * s)));
  const int interp = (nearest || s > 1.0) ? cv::INTER_NEAREST : cv::INTER_AREA;
  cv::Mat out;
  cv::resize(bgr, out, size, 0, 0, interp);
  return out;
}

}  // namespace

cv::Mat composeContactSheet(const std::vector<SheetCell>& cells, const ContactSheetOptions& o) {
  if (o.columns < 1 || o.thumbWidth < 8 || o.thumbHeight < 8 || o.padding < 0) {
    throw std::invalid_argument("composeContactSheet: bad layout options");
  }
  const int n = static_cast<int>(cells.size());
  const int columns = std::max(1, std::min(o.columns, n));
  const int rows = (n + columns - 1) / columns;
  const int cellW = o.thumbWidth + o.padding;
  const int cellH = o.thumbHeight + kCaptionHeight + o.padding;
  const int top = o.title.empty() ? 0 : kTitleHeight;
  cv::Mat sheet(top + rows * cellH + o.padding, columns * cellW + o.padding, CV_8UC3, kBackground);
  if (!o.title.empty()) drawText(sheet, o.title, {o.padding, 13}, sheet.cols - 2 * o.padding);

  for (int i = 0; i < n; ++i) {
    const cv::Point corner(o.padding + (i % columns) * cellW,
                           top + o.padding + (i / columns) * cellH);
    const cv::Rect box(corner, cv::Size(o.thumbWidth, o.thumbHeight));
    if (cells[i].image.empty()) {
      sheet(box).setTo(kEmptyCell);
      drawText(sheet, "n/a", {corner.x + 4, corner.y + o.thumbHeight / 2}, o.thumbWidth - 8);
    } else {
      const cv::Mat t = thumbnail(cells[i].image, box.size(), cells[i].nearest);
      const cv::Point offset((o.thumbWidth - t.cols) / 2, (o.thumbHeight - t.rows) / 2);
      t.copyTo(sheet(cv::Rect(corner + offset, t.size())));
    }
    drawText(sheet, cells[i].caption, {corner.x, corner.y + o.thumbHeight + kCaptionHeight - 3},
             o.thumbWidth);
  }
  return sheet;
}

}  // namespace simulcap
