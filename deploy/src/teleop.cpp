#include "scenebot/deploy/teleop.hpp"

#include <algorithm>
#include <cstdio>
#include <deque>
#include <stdexcept>

#include "scenebot/transport/topics.hpp"

namespace scenebot::deploy {
namespace {

namespace st = transport;
using std::chrono::milliseconds;

constexpr auto kBridgeSilent = milliseconds(1500);  // three missed 2 Hz heartbeats
constexpr auto kLoudEvery = milliseconds(1000);     // a repeated NOT CONFIRMED line at most this often

TeleopTime steady_now() {
  return std::chrono::duration_cast<TeleopTime>(std::chrono::steady_clock::now().time_since_epoch());
}

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

double ms(std::chrono::nanoseconds d) { return std::chrono::duration<double, std::milli>(d).count(); }

bool is_state(const std::string& s) {
  return s == "ZERO_TORQUE" || s == "RAMP" || s == "HOLD" || s == "ACTIVE" || s == "DAMPING";
}

bool armed(const std::string& state) { return state == "RAMP" || state == "HOLD" || state == "ACTIVE"; }

const char* kLabelNames[10] = {"l wrist terrain", "l wrist object", "r wrist terrain", "r wrist object", "l foot terrain",
                               "l foot object",   "r foot terrain", "r foot object",   "pelvis terrain", "pelvis object"};

}  // namespace

std::optional<BridgeReport> parse_bridge_report(const msg::Health& health) {
  if (health.service != "robot") return std::nullopt;
  // "STATE; fault F; e-stop engaged|clear; counts...; last command C"
  std::vector<std::string> parts;
  for (std::size_t at = 0; at <= health.detail.size();) {
    const std::size_t end = std::min(health.detail.find("; ", at), health.detail.size());
    parts.push_back(health.detail.substr(at, end - at));
    at = end + 2;
  }
  BridgeReport r;
  r.state = parts.front();
  if (!is_state(r.state)) return std::nullopt;
  bool latch = false;
  for (const auto& p : parts) {
    if (p.rfind("fault ", 0) == 0) r.fault = p.substr(6);
    if (p == "e-stop engaged" || p == "e-stop clear") {
      r.estop_engaged = p == "e-stop engaged";
      latch = true;
    }
    if (p.rfind("last command ", 0) == 0) r.last_command = p.substr(13);
  }
  if (!latch) return std::nullopt;
  r.finalized = health.state == 4;
  r.pid = health.pid;
  return r;
}

const char* to_string(Request request) {
  switch (request) {
    case Request::kEStop:
      return "E-STOP";
    case Request::kClearEStop:
      return "E-STOP CLEAR";
    case Request::kArm:
      return "ARM";
  }
  return "?";
}

// --- CommandTracker -------------------------------------------------------------------------------

CommandTracker::CommandTracker(std::chrono::nanoseconds confirm_within, int max_sends)
    : confirm_within_(confirm_within), max_sends_(max_sends) {
  if (confirm_within_.count() <= 0) throw std::invalid_argument("CommandTracker: confirm_within must be positive");
  if (max_sends_ < 1) throw std::invalid_argument("CommandTracker: max_sends must be at least 1");
}

void CommandTracker::drop(Request request, bool count_unconfirmed) {
  const auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.request == request; });
  if (it == pending_.end()) return;
  if (count_unconfirmed) ++unconfirmed_;
  pending_.erase(it);
}

void CommandTracker::sent(Request request, const std::string& source, TeleopTime now) {
  // what this request supersedes: never counted as unconfirmed (the operator moved on)
  if (request == Request::kEStop) {
    drop(Request::kArm, false);
    drop(Request::kClearEStop, false);
  } else if (request == Request::kClearEStop) {
    drop(Request::kEStop, false);
  }
  drop(request, false);  // pressed again: a new request
  pending_.push_back({request, source, now, now, 1});
}

void CommandTracker::disarmed() { drop(Request::kArm, false); }

std::vector<Outcome> CommandTracker::heard(const BridgeReport& report, TeleopTime heard) {
  std::vector<Outcome> out;
  if (report.finalized) return out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (heard < it->first_sent) {
      ++it;
      continue;
    }
    bool effect = false;
    switch (it->request) {
      case Request::kEStop:
        effect = report.state == "DAMPING" && report.estop_engaged;
        break;
      case Request::kClearEStop:
        effect = !report.estop_engaged;
        break;
      case Request::kArm:
        effect = armed(report.state);
        break;
    }
    const std::string refusal = "arm from " + it->source + ": refused";
    const bool refused = it->request == Request::kArm && !effect && report.last_command.rfind(refusal, 0) == 0;
    if (effect || refused) {
      out.push_back({it->request, refused ? Outcome::Kind::kRefused : Outcome::Kind::kConfirmed, heard - it->first_sent,
                     it->sends, refused ? report.last_command.substr(std::min(report.last_command.size(), refusal.size() + 2)) : std::string(), it->source});
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

std::vector<Outcome> CommandTracker::poll(TeleopTime now, bool bridge_matched) {
  std::vector<Outcome> out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (now - it->last_sent < confirm_within_) {
      ++it;
      continue;
    }
    const bool resend = it->request == Request::kEStop || (bridge_matched && it->sends < max_sends_);
    if (resend) {
      ++it->sends;
      it->last_sent = now;
      out.push_back({it->request, Outcome::Kind::kNotConfirmed, now - it->first_sent, it->sends, {}, it->source});
      ++it;
    } else {
      out.push_back({it->request, Outcome::Kind::kGivenUp, now - it->first_sent, it->sends, {}, it->source});
      ++unconfirmed_;
      it = pending_.erase(it);
    }
  }
  return out;
}

bool CommandTracker::pending(Request request) const {
  return std::any_of(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.request == request; });
}

bool CommandTracker::any_pending() const { return !pending_.empty(); }

// --- TeleopSession --------------------------------------------------------------------------------

struct TeleopSession::Wire {
  std::unique_ptr<st::Participant> participant;
  std::unique_ptr<st::Publisher<msg::ContactCommand>> contacts;
  std::unique_ptr<st::Publisher<msg::EStop>> arm;
  std::unique_ptr<st::Publisher<msg::EStop>> estop;
  std::unique_ptr<st::Subscriber<msg::Health>> health;
  // filled on the vendor's receive thread, drained by poll()
  std::mutex mutex;
  std::deque<std::pair<BridgeReport, TeleopTime>> reports;
  std::optional<BridgeReport> latest;
  TeleopTime latest_at{};
};

TeleopSession::TeleopSession(const config::TransportChoice& transport, std::string source,
                             std::function<void(const std::string&)> print)
    : transport_(transport), source_(std::move(source)), print_(std::move(print)), wire_(std::make_unique<Wire>()) {
  started_ = steady_now();
  Wire& w = *wire_;
  w.participant = st::Participant::create(transport_.config);
  w.contacts = std::make_unique<st::Publisher<msg::ContactCommand>>(*w.participant, topics::kContactCommand, st::Qos::command(8));
  w.arm = std::make_unique<st::Publisher<msg::EStop>>(*w.participant, topics::kArm, st::Qos::command(8));
  w.estop = std::make_unique<st::Publisher<msg::EStop>>(*w.participant, topics::kEStop, st::Qos::command(8));
  // transient local: the bridge's heartbeat writer is latched, so its current state arrives at the match
  w.health = std::make_unique<st::Subscriber<msg::Health>>(
      *w.participant, topics::kHealth, st::Qos::latched(16), [&w](const msg::Health& h) {
        const auto report = parse_bridge_report(h);
        if (!report) return;
        const TeleopTime t = steady_now();
        std::lock_guard lock(w.mutex);
        if (w.reports.size() >= 256) w.reports.pop_front();
        w.reports.emplace_back(*report, t);
        w.latest = *report;
        w.latest_at = t;
      });
}

TeleopSession::~TeleopSession() {
  // endpoints before their participant
  Wire& w = *wire_;
  w.health.reset();
  w.estop.reset();
  w.arm.reset();
  w.contacts.reset();
  w.participant.reset();
}

std::string TeleopSession::no_bridge_text() const {
  return "no robot bridge on domain " + std::to_string(transport_.config.domain_id) + " (vendor " +
         std::string(st::to_string(transport_.config.vendor)) + ")";
}

std::string TeleopSession::next_source() { return source_ + "#" + std::to_string(++requests_); }

BridgeView TeleopSession::bridge() const {
  BridgeView v;
  Wire& w = *wire_;
  const TeleopTime now = steady_now();
  {
    std::lock_guard lock(w.mutex);
    v.report = w.latest;
    v.since_heard = now - w.latest_at;
  }
  v.matched = v.report && !v.report->finalized && v.since_heard < kBridgeSilent && w.estop->matched() > 0;
  return v;
}

std::string TeleopSession::status_line(const BridgeView& v) const {
  if (v.matched) {
    return "robot bridge on domain " + std::to_string(transport_.config.domain_id) + ": " + v.report->state + ", fault " +
           v.report->fault + ", e-stop " + (v.report->estop_engaged ? "ENGAGED" : "clear");
  }
  std::string why = "nothing heard yet";
  if (v.report && v.report->finalized) {
    why = "the bridge stopped";
  } else if (v.report && v.since_heard >= kBridgeSilent) {
    why = "the bridge went silent";
  } else if (v.report) {
    why = "its e-stop reader is not matched yet";
  }
  return no_bridge_text() + ": " + why;
}

void TeleopSession::send_estop(bool engage) {
  const std::string src = next_source();
  msg::EStop e;
  e.stamp_ns = wall_ns();
  e.source = src;
  e.engage = engage;
  e.reason = engage ? "operator e-stop" : "operator cleared";
  wire_->estop->publish(e);
  ++sent_;
  tracker_.sent(engage ? Request::kEStop : Request::kClearEStop, src, steady_now());
}

void TeleopSession::send_operator(const char* word) {
  const std::string src = next_source();
  msg::EStop e;
  e.stamp_ns = wall_ns();
  e.source = src;
  e.engage = false;
  e.reason = word;
  wire_->arm->publish(e);
  ++sent_;
  if (std::string(word) == "arm") tracker_.sent(Request::kArm, src, steady_now());
  if (std::string(word) == "disarm") tracker_.disarmed();
}

bool TeleopSession::key(int ch) {
  if (ch == 'q') return false;
  const BridgeView v = bridge();
  const std::string nobody = v.matched ? "" : "; " + no_bridge_text();
  msg::ContactCommand cmd;
  cmd.stamp_ns = wall_ns();
  cmd.source = source_;
  if (ch >= '0' && ch <= '9') {
    const int i = ch == '0' ? 9 : ch - '1';
    labels_[static_cast<std::size_t>(i)] ^= 1;
    cmd.mode = 0;
    cmd.contact_labels = labels_;
    wire_->contacts->publish(cmd);
    ++sent_;
    print_("label " + std::to_string(i) + " (" + kLabelNames[i] + ") " + (labels_[static_cast<std::size_t>(i)] ? "on" : "off"));
  } else if (ch == 'c') {
    labels_ = {};
    cmd.mode = 0;
    cmd.contact_labels = labels_;
    wire_->contacts->publish(cmd);
    ++sent_;
    print_("all labels off");
  } else if (ch == 'r') {
    cmd.mode = 1;
    wire_->contacts->publish(cmd);
    ++sent_;
    print_("labels released to the clip's");
  } else if (ch == 'a' || ch == 'g' || ch == 'd') {
    const char* word = ch == 'a' ? "arm" : ch == 'g' ? "active" : "disarm";
    send_operator(word);
    print_(std::string(word) + " sent" + nobody);
  } else if (ch == 'x') {
    send_estop(true);
    print_("E-STOP sent" + nobody);
  } else if (ch == 'z') {
    send_estop(false);
    print_("e-stop clear sent (arm again with a)" + nobody);
  }
  return true;
}

void TeleopSession::poll() {
  // the bridge's reports: confirmations and refusals
  std::deque<std::pair<BridgeReport, TeleopTime>> reports;
  {
    std::lock_guard lock(wire_->mutex);
    reports.swap(wire_->reports);
  }
  const auto say = [&](const Outcome& o, const BridgeView& v) {
    const std::string what = to_string(o.request);
    switch (o.kind) {
      case Outcome::Kind::kConfirmed: {
        char t[32];
        std::snprintf(t, sizeof t, "%.1f ms", ms(o.since_first_send));
        print_(what + " confirmed by the robot bridge in " + t + (o.sends > 1 ? " (sent " + std::to_string(o.sends) + " times)" : "") +
               (v.report ? ": " + v.report->state + ", e-stop " + (v.report->estop_engaged ? "engaged" : "clear") : ""));
        break;
      }
      case Outcome::Kind::kRefused:
        print_("!!! " + what + " REFUSED by the robot bridge: " + o.detail + " !!!");
        break;
      case Outcome::Kind::kNotConfirmed:
      case Outcome::Kind::kGivenUp: {
        const std::string why = v.matched ? "the bridge reports " + v.report->state + ", e-stop " +
                                                (v.report->estop_engaged ? "engaged" : "clear")
                                          : no_bridge_text();
        char t[32];
        std::snprintf(t, sizeof t, "%.0f ms", ms(o.since_first_send));
        if (o.kind == Outcome::Kind::kGivenUp) {
          print_("!!! " + what + " NOT CONFIRMED: given up after " + std::to_string(o.sends) + " send(s) in " + t + " (" + why +
                 "); press the key again !!!");
        } else {
          print_("!!! " + what + " NOT CONFIRMED after " + t + " (" + why + "): re-sent, send " + std::to_string(o.sends) + " !!!");
        }
        break;
      }
    }
  };
  for (const auto& [report, at] : reports) {
    BridgeView v;
    v.report = report;
    for (const auto& o : tracker_.heard(report, at)) say(o, v);
  }
  // the live view: a line whenever it changes
  const BridgeView v = bridge();
  const std::string status = status_line(v);
  if (status != last_status_) {
    if (v.matched && !ever_matched_) {
      char t[64];
      std::snprintf(t, sizeof t, "robot bridge matched %.0f ms after start (pid %u)", ms(steady_now() - started_), v.report->pid);
      print_(t);
      ever_matched_ = true;
    }
    print_(status);
    last_status_ = status;
  }
  // re-sends, loudly (a repeated line at most once a second)
  const TeleopTime now = steady_now();
  for (const auto& o : tracker_.poll(now, v.matched)) {
    if (o.kind == Outcome::Kind::kNotConfirmed) {
      msg::EStop e;
      e.stamp_ns = wall_ns();
      e.source = o.source;
      if (o.request == Request::kArm) {
        e.reason = "arm";
        wire_->arm->publish(e);
      } else {
        e.engage = o.request == Request::kEStop;
        e.reason = e.engage ? "operator e-stop" : "operator cleared";
        wire_->estop->publish(e);
      }
      ++sent_;
    }
    if (o.kind != Outcome::Kind::kNotConfirmed || o.sends == 2 || now - last_loud_ >= kLoudEvery) {
      say(o, v);
      last_loud_ = now;
    }
  }
}

}  // namespace scenebot::deploy
