// OMOMO clips as holosoma ships them: a torch.save() zip holding one float32 tensor T x 591
// ("<name>/data.pkl" describes it, "<name>/data/<key>" holds the raw little-endian values).
// The pickle is run on a tiny stack machine that knows only the opcodes torch.save writes, to learn
// the tensor's storage key, dtype, shape, stride and offset; nothing in it is ever executed.
#include <zip.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "file_io.hpp"
#include "zip_archive.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

namespace {

constexpr std::size_t kColumns = 591;
constexpr std::size_t kJointCol = 162, kObjectPosCol = 318, kObjectQuatCol = 321;  // quaternion x y z w
using detail::ZipDiscard;

std::vector<std::uint8_t> read_entry(zip_t* zip, const std::string& name, const std::string& path) {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(zip, name.c_str(), 0, &st) != 0 || (st.valid & ZIP_STAT_SIZE) == 0 || (st.valid & ZIP_STAT_INDEX) == 0) {
    throw FormatError(path + ": no entry '" + name + "'");
  }
  return detail::read_zip_entry(zip, st.index, st.size, path + ":" + name);
}

// --- the pickle of one tensor ------------------------------------------------------------------

struct Value;
using ValuePtr = std::shared_ptr<const Value>;  // shared: memo references must not copy (no blow-up)
struct Value {
  enum Kind { kInt, kString, kTuple, kGlobal, kPersistentId, kMark, kOther } kind = kOther;
  long long integer = 0;
  std::string text;
  std::vector<ValuePtr> items;
  int depth = 0;  ///< tuples nested inside this one
};

// torch.save's tensor pickle nests tuples 2 deep; a hostile pickle could nest them a million deep in
// a few hundred compressed bytes, and releasing such a chain recurses once per level.
constexpr int kMaxTupleDepth = 64;

struct TensorRef {
  std::string storage_type;  ///< e.g. torch.FloatStorage
  std::string key;           ///< data/<key>
  long long numel = 0;       ///< storage elements
  long long offset = 0;
  std::vector<long long> shape, stride;
};

class Unpickler {
 public:
  Unpickler(const std::vector<std::uint8_t>& bytes, std::string source) : b_(bytes), source_(std::move(source)) {}

  TensorRef run() {
    for (;;) {
      at_ = i_;
      const std::uint8_t op = byte();
      switch (op) {
        case 0x80:  // PROTO
          byte();
          break;
        case 0x95:  // FRAME
          take(8);
          break;
        case 'c': {  // GLOBAL module\nname\n
          std::string name = line();
          name += "." + line();
          push(make(Value::kGlobal, 0, name));
          break;
        }
        case 'q':  // BINPUT
          memo_[byte()] = top();
          break;
        case 'r':  // LONG_BINPUT
          memo_[uint(4)] = top();
          break;
        case 0x94:  // MEMOIZE
          memo_[memo_.size()] = top();
          break;
        case 'h':  // BINGET
          push(get(byte()));
          break;
        case 'j':  // LONG_BINGET
          push(get(uint(4)));
          break;
        case '(':  // MARK
          push(make(Value::kMark));
          break;
        case 'X':  // BINUNICODE
          push(make(Value::kString, 0, str(uint(4))));
          break;
        case 0x8c:  // SHORT_BINUNICODE
          push(make(Value::kString, 0, str(byte())));
          break;
        case 'K':  // BININT1
          push(make(Value::kInt, byte()));
          break;
        case 'M':  // BININT2
          push(make(Value::kInt, static_cast<long long>(uint(2))));
          break;
        case 'J':  // BININT
          push(make(Value::kInt, static_cast<std::int32_t>(uint(4))));
          break;
        case ')':  // EMPTY_TUPLE
          push(tuple(0));
          break;
        case 0x85:  // TUPLE1
          push(tuple(1));
          break;
        case 0x86:  // TUPLE2
          push(tuple(2));
          break;
        case 0x87:  // TUPLE3
          push(tuple(3));
          break;
        case 't': {  // TUPLE
          ValuePtr t = tuple(since_mark());
          pop_mark();
          push(std::move(t));
          break;
        }
        case 'N':
        case 0x88:
        case 0x89:
        case '}':
        case ']':  // None, True, False, {}, []
          push(make(Value::kOther));
          break;
        case 's':  // SETITEM (the dict stays)
          pop();
          pop();
          break;
        case 'a':  // APPEND
          pop();
          break;
        case 'u':
        case 'e': {  // SETITEMS, APPENDS
          const std::size_t n = since_mark();
          for (std::size_t k = 0; k < n; ++k) pop();
          pop_mark();
          break;
        }
        case 'Q': {  // BINPERSID
          ValuePtr pid = pop();
          if (pid->kind != Value::kTuple) fail("persistent id is not a tuple");
          auto v = std::make_shared<Value>(*pid);
          v->kind = Value::kPersistentId;
          push(v);
          break;
        }
        case 'R': {  // REDUCE
          ValuePtr args = pop();
          ValuePtr callable = pop();
          if (callable->kind == Value::kGlobal && callable->text == "torch._utils._rebuild_tensor_v2") {
            tensor(*args);
          }
          push(make(Value::kOther));
          break;
        }
        case '.':  // STOP
          if (!found_) fail("the pickle holds no tensor");
          return ref_;
        default:
          fail("unsupported pickle opcode 0x" + hex(op));
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw FormatError(source_ + ": byte " + std::to_string(at_) + ": " + why);
  }
  static std::string hex(std::uint8_t v) {
    const char* d = "0123456789abcdef";
    return {d[v >> 4], d[v & 15]};
  }
  std::uint8_t byte() {
    if (i_ >= b_.size()) fail("pickle ends early");
    return b_[i_++];
  }
  const std::uint8_t* take(std::size_t n) {
    if (n > b_.size() - i_) fail("pickle ends early");
    const std::uint8_t* p = b_.data() + i_;
    i_ += n;
    return p;
  }
  std::size_t uint(int n) {
    const std::uint8_t* p = take(static_cast<std::size_t>(n));
    std::size_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = v << 8 | p[k];
    return v;
  }
  std::string str(std::size_t n) {
    const std::uint8_t* p = take(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  std::string line() {
    std::string s;
    for (std::uint8_t c = byte(); c != '\n'; c = byte()) s += static_cast<char>(c);
    return s;
  }
  static ValuePtr make(Value::Kind kind, long long integer = 0, std::string text = {}) {
    auto v = std::make_shared<Value>();
    v->kind = kind;
    v->integer = integer;
    v->text = std::move(text);
    return v;
  }
  void push(ValuePtr v) {
    if (stack_.size() > 10000) fail("pickle stack too deep");
    stack_.push_back(std::move(v));
  }
  ValuePtr pop() {
    if (stack_.empty() || stack_.back()->kind == Value::kMark) fail("pickle stack underflow");
    ValuePtr v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  ValuePtr top() const {
    if (stack_.empty()) fail("pickle stack underflow");
    return stack_.back();
  }
  ValuePtr get(std::size_t index) const {
    const auto it = memo_.find(index);
    if (it == memo_.end()) fail("pickle memo " + std::to_string(index) + " unset");
    return it->second;
  }
  std::size_t since_mark() const {
    for (std::size_t k = stack_.size(); k-- > 0;) {
      if (stack_[k]->kind == Value::kMark) return stack_.size() - 1 - k;
    }
    fail("pickle MARK missing");
  }
  void pop_mark() {
    if (stack_.empty() || stack_.back()->kind != Value::kMark) fail("pickle MARK missing");
    stack_.pop_back();
  }
  ValuePtr tuple(std::size_t n) {
    if (n > stack_.size()) fail("pickle stack underflow");
    auto v = std::make_shared<Value>();
    v->kind = Value::kTuple;
    v->items.resize(n);
    for (std::size_t k = n; k-- > 0;) {
      v->items[k] = pop();
      v->depth = std::max(v->depth, v->items[k]->depth + 1);
    }
    if (v->depth > kMaxTupleDepth) fail("pickle nests tuples more than " + std::to_string(kMaxTupleDepth) + " deep");
    return v;
  }
  static bool ints(const Value& v, std::vector<long long>& out) {
    if (v.kind != Value::kTuple) return false;
    out.clear();
    for (const ValuePtr& item : v.items) {
      if (item->kind != Value::kInt) return false;
      out.push_back(item->integer);
    }
    return true;
  }
  // _rebuild_tensor_v2(storage, storage_offset, size, stride, requires_grad, backward_hooks)
  void tensor(const Value& args) {
    if (found_) fail("the pickle holds more than one tensor");
    if (args.kind != Value::kTuple || args.items.size() < 4) fail("unexpected _rebuild_tensor_v2 arguments");
    const Value& pid = *args.items[0];
    // ('storage', storage type, key, location, numel)
    if (pid.kind != Value::kPersistentId || pid.items.size() != 5 || pid.items[0]->text != "storage" ||
        pid.items[1]->kind != Value::kGlobal || pid.items[2]->kind != Value::kString ||
        pid.items[4]->kind != Value::kInt) {
      fail("unexpected tensor storage reference");
    }
    ref_.storage_type = pid.items[1]->text;
    ref_.key = pid.items[2]->text;
    ref_.numel = pid.items[4]->integer;
    if (args.items[1]->kind != Value::kInt) fail("tensor storage offset is not an integer");
    ref_.offset = args.items[1]->integer;
    if (!ints(*args.items[2], ref_.shape) || !ints(*args.items[3], ref_.stride))
      fail("tensor size or stride malformed");
    found_ = true;
  }

  const std::vector<std::uint8_t>& b_;
  std::string source_;
  std::size_t i_ = 0, at_ = 0;
  std::vector<ValuePtr> stack_;
  std::map<std::size_t, ValuePtr> memo_;
  TensorRef ref_;
  bool found_ = false;
};

}  // namespace

const std::vector<std::string>& smplh_joint_names() {
  static const std::vector<std::string> kNames = {
      "Pelvis",   "L_Hip",    "L_Knee",   "L_Ankle",   "L_Toe",     "R_Hip",     "R_Knee",     "R_Ankle",    "R_Toe",
      "Torso",    "Spine",    "Chest",    "Neck",      "Head",      "L_Thorax",  "L_Shoulder", "L_Elbow",    "L_Wrist",
      "L_Index1", "L_Index2", "L_Index3", "L_Middle1", "L_Middle2", "L_Middle3", "L_Pinky1",   "L_Pinky2",   "L_Pinky3",
      "L_Ring1",  "L_Ring2",  "L_Ring3",  "L_Thumb1",  "L_Thumb2",  "L_Thumb3",  "R_Thorax",   "R_Shoulder", "R_Elbow",
      "R_Wrist",  "R_Index1", "R_Index2", "R_Index3",  "R_Middle1", "R_Middle2", "R_Middle3",  "R_Pinky1",   "R_Pinky2",
      "R_Pinky3", "R_Ring1",  "R_Ring2",  "R_Ring3",   "R_Thumb1",  "R_Thumb2",  "R_Thumb3",
  };
  return kNames;
}

HumanMotion read_omomo_pt(const std::string& path, ObjectTrack* object, double fps) {
  if (!std::isfinite(fps) || fps <= 0) throw std::invalid_argument(path + ": fps must be positive");
  int code = 0;
  std::unique_ptr<zip_t, ZipDiscard> zip(zip_open(path.c_str(), ZIP_RDONLY, &code));
  if (!zip) {
    zip_error_t err;
    zip_error_init_with_code(&err, code);
    const std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    throw FormatError(path + ": byte 0: not a torch zip archive: " + why);
  }
  // The archive's top folder is the name it was saved under: "<name>/data.pkl".
  std::string prefix;
  const zip_int64_t entries = zip_get_num_entries(zip.get(), 0);
  for (zip_int64_t i = 0; i < entries && prefix.empty(); ++i) {
    const char* name = zip_get_name(zip.get(), static_cast<zip_uint64_t>(i), 0);
    const std::string n = name != nullptr ? name : "";
    const std::size_t slash = n.find('/');
    if (slash != std::string::npos && n.substr(slash) == "/data.pkl") prefix = n.substr(0, slash + 1);
  }
  if (prefix.empty()) throw FormatError(path + ": byte 0: no <name>/data.pkl: not a torch.save archive");

  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(zip.get(), (prefix + "byteorder").c_str(), 0, &st) == 0) {
    const std::vector<std::uint8_t> order = read_entry(zip.get(), prefix + "byteorder", path);
    if (std::string(order.begin(), order.end()) != "little") {
      throw FormatError(path + ":" + prefix + "byteorder: byte 0: not little-endian");
    }
  }

  const std::string pkl = prefix + "data.pkl";
  const TensorRef ref = Unpickler(read_entry(zip.get(), pkl, path), path + ":" + pkl).run();
  const std::string why_prefix = path + ":" + pkl + ": ";
  if (ref.storage_type != "torch.FloatStorage") throw FormatError(why_prefix + ref.storage_type + ", expected float32");
  if (ref.shape.size() != 2 || ref.shape[0] <= 0 || ref.shape[1] != static_cast<long long>(kColumns)) {
    std::string s;
    for (const long long d : ref.shape) s += (s.empty() ? "" : ", ") + std::to_string(d);
    throw FormatError(why_prefix + "tensor shape (" + s + "), expected (T, 591)");
  }
  if (ref.stride != std::vector<long long>{static_cast<long long>(kColumns), 1} || ref.offset != 0) {
    throw FormatError(why_prefix + "tensor is not a contiguous T x 591 array at offset 0");
  }
  const auto frames = static_cast<std::size_t>(ref.shape[0]);
  const std::string data_name = prefix + "data/" + ref.key;
  const std::vector<std::uint8_t> data = read_entry(zip.get(), data_name, path);
  if (ref.numel < ref.shape[0] * ref.shape[1] || data.size() != static_cast<std::size_t>(ref.numel) * 4) {
    throw FormatError(path + ":" + data_name + ": byte 0: " + std::to_string(data.size()) + " bytes, the pickle says " +
                      std::to_string(ref.numel) + " float32 for " + std::to_string(frames) + " x 591");
  }
  auto at = [&](std::size_t f, std::size_t c) {
    float v = 0;
    std::memcpy(&v, data.data() + 4 * (f * kColumns + c), 4);  // little-endian, checked above
    return static_cast<double>(v);
  };

  HumanMotion m;
  m.fps = fps;
  m.joint_names = smplh_joint_names();  // world positions only: no hierarchy, no orientations
  const std::size_t nj = m.joint_names.size();
  m.positions.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    m.positions[f].reserve(nj);
    for (std::size_t j = 0; j < nj; ++j) {
      m.positions[f].emplace_back(at(f, kJointCol + 3 * j), at(f, kJointCol + 3 * j + 1), at(f, kJointCol + 3 * j + 2));
    }
  }
  m.validate(path);

  if (object != nullptr) {
    ObjectTrack track;
    track.fps = fps;
    for (std::size_t f = 0; f < frames; ++f) {
      const Eigen::Vector3d p(at(f, kObjectPosCol), at(f, kObjectPosCol + 1), at(f, kObjectPosCol + 2));
      Eigen::Quaterniond q(at(f, kObjectQuatCol + 3), at(f, kObjectQuatCol), at(f, kObjectQuatCol + 1),
                           at(f, kObjectQuatCol + 2));
      if (!p.allFinite()) throw FormatError(path + ": frame " + std::to_string(f) + ": object position not finite");
      if (!detail::normalize_unit(q)) {
        throw FormatError(path + ": frame " + std::to_string(f) + ": object quaternion norm " +
                          std::to_string(q.norm()) + " is not 1");
      }
      track.pos_w.push_back(p);
      track.quat_w.push_back(q);
    }
    *object = std::move(track);
  }
  return m;
}

}  // namespace scenebot::motion
