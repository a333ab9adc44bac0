// BVH (Biovision hierarchy): a joint tree with per-joint channels, then one line of channel values
// per frame. Parsed in one pass over the text without per-number allocations; the hierarchy is
// walked with an explicit stack so that deeply nested (or hostile) files cannot overflow the call stack.
#include <charconv>
#include <climits>
#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "file_io.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Whitespace-separated tokens with line numbers; error messages are "source:line: why".
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  /// The next token (possibly on a later line), or an empty view at the end of the text.
  std::string_view next() {
    skip_space(true);
    token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_blank(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    return text_.substr(start, pos_ - start);
  }

  std::string_view peek() {
    const std::size_t pos = pos_;
    const int line = line_, token_line = token_line_;
    const std::string_view tok = next();
    pos_ = pos;
    line_ = line;
    token_line_ = token_line;
    return tok;
  }

  /// The rest of the current line, trimmed (joint names may contain spaces); moves past it.
  std::string_view rest_of_line() {
    skip_space(false);
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::size_t end = pos_;
    while (end > start && is_blank(text_[end - 1])) --end;
    token_line_ = line_;
    return text_.substr(start, end - start);
  }

  void expect(std::string_view want) {
    const std::string_view tok = next();
    if (tok != want) fail("expected '" + std::string(want) + "', got " + describe(tok));
  }

  double number() {
    const std::string_view tok = next();
    if (tok.empty()) fail("file ends where a number was expected");
    return parse_number(tok.data(), tok.data() + tok.size());
  }

  /// A finite double filling [first, last) exactly.
  double parse_number(const char* first, const char* last) const {
    const char* p = first;
    if (p != last && *p == '+') ++p;  // from_chars refuses the '+' that some exporters write
    double v = 0;
    const auto [end, ec] = std::from_chars(p, last, v);
    const std::string_view tok(first, static_cast<std::size_t>(last - first));
    if (ec == std::errc::result_out_of_range) fail("number " + detail::quote(tok) + " out of range");
    if (ec != std::errc() || end != last) fail("bad number " + detail::quote(tok));
    if (!std::isfinite(v)) fail("value " + detail::quote(tok) + " is not finite");
    return v;
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw FormatError(source_ + ":" + std::to_string(token_line_) + ": " + why);
  }

  static std::string describe(std::string_view tok) { return tok.empty() ? "end of file" : detail::quote(tok); }

  std::string_view text() const { return text_; }
  std::size_t pos() const { return pos_; }
  int line() const { return line_; }
  void set_token_line(int line) { token_line_ = line; }
  /// Moves to the start of the next line; the rest of this one must be blank.
  void end_line() {
    skip_space(false);
    if (pos_ < text_.size() && text_[pos_] != '\n') {
      token_line_ = line_;
      fail("unexpected " + detail::quote(rest_of_line()) + " at the end of the line");
    }
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }
  void seek(std::size_t pos, int line) {
    pos_ = pos;
    line_ = line;
  }

 private:
  void skip_space(bool newlines) {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        if (!newlines) return;
        ++line_;
      } else if (!is_blank(c)) {
        return;
      }
      ++pos_;
    }
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

bool channel_of(std::string_view name, BvhChannel& out) {
  static constexpr std::pair<std::string_view, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXpos}, {"Yposition", BvhChannel::kYpos}, {"Zposition", BvhChannel::kZpos},
      {"Xrotation", BvhChannel::kXrot}, {"Yrotation", BvhChannel::kYrot}, {"Zrotation", BvhChannel::kZrot}};
  for (const auto& [n, c] : kNames) {
    if (n == name) {
      out = c;
      return true;
    }
  }
  return false;
}

/// OFFSET and CHANNELS of a joint, in either order (exporters differ); OFFSET is required.
void parse_joint_body(Lexer& lex, BvhJoint& joint) {
  bool have_offset = false, have_channels = false;
  for (;;) {
    const std::string_view tok = lex.peek();
    if (tok == "OFFSET") {
      lex.next();
      if (have_offset) lex.fail("second OFFSET in joint '" + joint.name + "'");
      for (int k = 0; k < 3; ++k) joint.offset[k] = lex.number();
      have_offset = true;
    } else if (tok == "CHANNELS" && !joint.end_site) {
      lex.next();
      if (have_channels) lex.fail("second CHANNELS in joint '" + joint.name + "'");
      const std::string_view count_tok = lex.next();
      int count = -1;
      const auto [end, ec] = std::from_chars(count_tok.data(), count_tok.data() + count_tok.size(), count);
      if (ec != std::errc() || end != count_tok.data() + count_tok.size() || count < 0 || count > 6) {
        lex.fail("CHANNELS count " + Lexer::describe(count_tok) + " is not 0 to 6");
      }
      unsigned seen = 0;
      for (int k = 0; k < count; ++k) {
        const std::string_view name = lex.next();
        BvhChannel c{};
        if (!channel_of(name, c)) lex.fail("unknown channel " + Lexer::describe(name));
        const unsigned bit = 1u << static_cast<unsigned>(c);
        if ((seen & bit) != 0) lex.fail("channel " + std::string(name) + " listed twice");
        seen |= bit;
        joint.channels.push_back(c);
      }
      have_channels = true;
    } else {
      break;
    }
  }
  if (!have_offset) {
    lex.next();
    lex.fail("joint '" + joint.name + "' has no OFFSET");
  }
}

}  // namespace

BvhClip parse_bvh(std::string_view text, const std::string& source) {
  Lexer lex(text, source);
  BvhClip clip;
  std::set<std::string> names;

  // --- hierarchy: ROOT { OFFSET CHANNELS (JOINT {...} | End Site {...})* }, possibly several roots
  lex.expect("HIERARCHY");
  std::vector<int> open;  // joints whose '{' is not yet closed
  auto add_joint = [&](std::string name, bool end_site) {
    if (name.empty()) lex.fail("joint without a name");
    if (!names.insert(name).second) lex.fail("duplicate joint name " + detail::quote(name));
    BvhJoint joint;
    joint.name = std::move(name);
    joint.parent = open.empty() ? -1 : open.back();
    joint.end_site = end_site;
    lex.expect("{");
    parse_joint_body(lex, joint);
    clip.joints.push_back(std::move(joint));
  };

  if (lex.next() != "ROOT") lex.fail("expected ROOT after HIERARCHY");
  add_joint(std::string(lex.rest_of_line()), false);
  open.push_back(0);
  while (!open.empty()) {
    const std::string_view tok = lex.next();
    if (tok == "JOINT") {
      add_joint(std::string(lex.rest_of_line()), false);
      open.push_back(static_cast<int>(clip.joints.size()) - 1);
    } else if (tok == "End") {
      if (lex.rest_of_line() != "Site") lex.fail("expected 'End Site'");
      add_joint(clip.joints[static_cast<std::size_t>(open.back())].name + "_end", true);
      lex.expect("}");
    } else if (tok == "}") {
      open.pop_back();
      if (open.empty() && lex.peek() == "ROOT") {
        lex.next();
        add_joint(std::string(lex.rest_of_line()), false);
        open.push_back(static_cast<int>(clip.joints.size()) - 1);
      }
    } else {
      lex.fail("expected JOINT, End Site or '}', got " + Lexer::describe(tok));
    }
  }

  // --- motion header
  lex.expect("MOTION");
  std::size_t num_channels = 0;
  for (const BvhJoint& j : clip.joints) num_channels += j.channels.size();
  if (num_channels == 0) lex.fail("the skeleton has no channels");

  lex.expect("Frames:");
  const std::string_view frames_tok = lex.next();
  long long declared = -1;
  {
    const auto [end, ec] = std::from_chars(frames_tok.data(), frames_tok.data() + frames_tok.size(), declared);
    if (ec != std::errc() || end != frames_tok.data() + frames_tok.size() || declared < 1 || declared > INT_MAX) {
      lex.fail("Frames: " + Lexer::describe(frames_tok) + " is not a positive frame count");
    }
  }
  lex.expect("Frame");
  lex.expect("Time:");
  clip.frame_time_s = lex.number();
  if (clip.frame_time_s <= 0) lex.fail("Frame Time must be positive");
  lex.end_line();

  // --- frames: one line each, exactly num_channels values
  const std::size_t frames = static_cast<std::size_t>(declared);
  std::vector<double> values;
  // Reserve from what the text can hold (>= 2 bytes per value), not from the declared count alone.
  const std::size_t room = (text.size() - lex.pos()) / (2 * num_channels) + 1;
  values.reserve((frames < room ? frames : room) * num_channels);
  std::size_t done = 0;
  const char* const text_end = text.data() + text.size();
  while (lex.pos() < text.size()) {
    const int line = lex.line();
    const char* p = text.data() + lex.pos();
    const char* eol = p;
    while (eol != text_end && *eol != '\n') ++eol;
    lex.set_token_line(line);
    lex.seek(static_cast<std::size_t>(eol - text.data()) + (eol != text_end ? 1 : 0), line + 1);

    std::size_t count = 0;
    for (;;) {
      while (p != eol && is_blank(*p)) ++p;
      if (p == eol) break;
      const char* q = p;
      while (q != eol && !is_blank(*q)) ++q;
      if (count == 0 && done == frames) lex.fail("more frame lines than Frames: " + std::to_string(frames));
      if (count == num_channels) {
        lex.fail("frame " + std::to_string(done) + " has more than " + std::to_string(num_channels) + " values");
      }
      values.push_back(lex.parse_number(p, q));
      ++count;
      p = q;
    }
    if (count == 0) continue;  // blank lines are tolerated
    if (count != num_channels) {
      lex.fail("frame " + std::to_string(done) + " has " + std::to_string(count) + " values, the hierarchy has " +
               std::to_string(num_channels) + " channels");
    }
    ++done;
  }
  if (done != frames) {
    lex.set_token_line(lex.line());
    lex.fail("file ends after " + std::to_string(done) + " of " + std::to_string(frames) + " frames");
  }
  clip.motion = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(num_channels));
  return clip;
}

BvhClip read_bvh(const std::string& path) { return parse_bvh(detail::read_file(path), path); }

HumanMotion bvh_to_human(const BvhClip& clip, const BvhImport& options) {
  if (!std::isfinite(options.scale) || options.scale <= 0)
    throw std::invalid_argument("bvh_to_human: scale must be positive");
  if (!std::isfinite(clip.frame_time_s) || clip.frame_time_s <= 0) {
    throw std::invalid_argument("bvh_to_human: frame time must be positive");
  }
  const std::size_t nj = clip.joints.size();
  std::vector<Eigen::Index> first_channel(nj);
  Eigen::Index num_channels = 0;
  for (std::size_t j = 0; j < nj; ++j) {
    const int parent = clip.joints[j].parent;
    if (parent < -1 || parent >= static_cast<int>(j)) {
      throw std::invalid_argument("bvh_to_human: joint " + clip.joints[j].name + " does not follow its parent");
    }
    first_channel[j] = num_channels;
    num_channels += static_cast<Eigen::Index>(clip.joints[j].channels.size());
  }
  if (clip.motion.cols() != num_channels) {
    throw std::invalid_argument("bvh_to_human: motion has " + std::to_string(clip.motion.cols()) +
                                " columns, joints have " + std::to_string(num_channels) + " channels");
  }

  HumanMotion out;
  // BVH prints the frame time with ~6 decimals (0.033333): snap 1/dt to the whole rate it stands for.
  out.fps = 1.0 / clip.frame_time_s;
  if (std::abs(out.fps - std::round(out.fps)) < 0.01) out.fps = std::round(out.fps);

  std::vector<int> out_index(nj, -1);
  for (std::size_t j = 0; j < nj; ++j) {
    const BvhJoint& joint = clip.joints[j];
    if (joint.end_site && !options.end_sites) continue;
    out_index[j] = out.num_joints();
    out.joint_names.push_back(joint.name);
    // An End Site's parent is always a joint (never another End Site), so it is always kept.
    out.parents.push_back(joint.parent < 0 ? -1 : out_index[static_cast<std::size_t>(joint.parent)]);
  }

  // (x, y, z) -> (x, -z, y): +Y-up to +Z-up as a rotation (det +1), so orientations stay proper.
  Eigen::Matrix3d to_world = Eigen::Matrix3d::Identity();
  if (options.y_up) to_world << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;

  const Eigen::Index frames = clip.motion.rows();
  out.positions.resize(static_cast<std::size_t>(frames));
  out.orientations.resize(static_cast<std::size_t>(frames));
  std::vector<Eigen::Matrix3d> rot_w(nj);
  std::vector<Eigen::Vector3d> pos_w(nj);
  for (Eigen::Index f = 0; f < frames; ++f) {
    for (std::size_t j = 0; j < nj; ++j) {
      const BvhJoint& joint = clip.joints[j];
      Eigen::Vector3d t = joint.offset;
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      for (std::size_t k = 0; k < joint.channels.size(); ++k) {
        const double v = clip.motion(f, first_channel[j] + static_cast<Eigen::Index>(k));
        switch (joint.channels[k]) {
          case BvhChannel::kXpos:
            t.x() = v;
            break;
          case BvhChannel::kYpos:
            t.y() = v;
            break;
          case BvhChannel::kZpos:
            t.z() = v;
            break;
          case BvhChannel::kXrot:
            r = r * Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitX());
            break;
          case BvhChannel::kYrot:
            r = r * Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitY());
            break;
          case BvhChannel::kZrot:
            r = r * Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitZ());
            break;
        }
      }
      if (joint.parent < 0) {
        pos_w[j] = t;
        rot_w[j] = r;
      } else {
        const auto p = static_cast<std::size_t>(joint.parent);
        pos_w[j] = pos_w[p] + rot_w[p] * t;
        rot_w[j] = rot_w[p] * r;
      }
    }
    auto& positions = out.positions[static_cast<std::size_t>(f)];
    auto& orientations = out.orientations[static_cast<std::size_t>(f)];
    positions.reserve(static_cast<std::size_t>(out.num_joints()));
    orientations.reserve(static_cast<std::size_t>(out.num_joints()));
    for (std::size_t j = 0; j < nj; ++j) {
      if (out_index[j] < 0) continue;
      positions.push_back(to_world * pos_w[j] * options.scale);
      orientations.push_back(Eigen::Quaterniond(to_world * rot_w[j]).normalized());
    }
  }
  // Finite channels can still overflow in the sums (offsets near 1e308): refuse rather than return inf.
  out.validate("bvh_to_human");
  return out;
}

}  // namespace scenebot::motion
