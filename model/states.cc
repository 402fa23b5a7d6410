#include "model/states.h"

namespace dem {
namespace {

// Name() over every value of an enum, for Parse*().
template <typename E, size_t N>
bool ParseByName(std::string_view name, const E (&all)[N], E* out) {
  for (E e : all) {
    if (name == Name(e)) {
      *out = e;
      return true;
    }
  }
  return false;
}

}  // namespace

const char* Name(CaseState s) {
  switch (s) {
    case CaseState::kQueued: return "queued";
    case CaseState::kRunning: return "running";
    case CaseState::kSucceeded: return "succeeded";
    case CaseState::kFailed: return "failed";
    case CaseState::kCancelled: return "cancelled";
  }
  return "unknown";
}

bool ParseCaseState(std::string_view name, CaseState* out) {
  static constexpr CaseState kAll[] = {CaseState::kQueued, CaseState::kRunning,
                                       CaseState::kSucceeded, CaseState::kFailed,
                                       CaseState::kCancelled};
  return ParseByName(name, kAll, out);
}

bool IsFinal(CaseState s) {
  return s == CaseState::kSucceeded || s == CaseState::kFailed || s == CaseState::kCancelled;
}

const char* Name(Phase p) {
  switch (p) {
    case Phase::kStarting: return "starting";
    case Phase::kSettling: return "settling";
    case Phase::kRunning: return "running";
    case Phase::kUploading: return "uploading";
  }
  return "unknown";
}

bool ParsePhase(std::string_view name, Phase* out) {
  static constexpr Phase kAll[] = {Phase::kStarting, Phase::kSettling, Phase::kRunning,
                                   Phase::kUploading};
  return ParseByName(name, kAll, out);
}

const char* Name(StopReason r) {
  switch (r) {
    case StopReason::kAtRest: return "at_rest";
    case StopReason::kMaxTime: return "max_time";
    case StopReason::kEndTime: return "end_time";
    case StopReason::kInterrupted: return "interrupted";
  }
  return "unknown";
}

bool ParseStopReason(std::string_view name, StopReason* out) {
  static constexpr StopReason kAll[] = {StopReason::kAtRest, StopReason::kMaxTime,
                                        StopReason::kEndTime, StopReason::kInterrupted};
  return ParseByName(name, kAll, out);
}

const char* Name(SettleReason r) {
  switch (r) {
    case SettleReason::kNone: return "";
    case SettleReason::kSettled: return "settled";
    case SettleReason::kMaxTime: return "max_time";
    case SettleReason::kInterrupted: return "interrupted";
  }
  return "unknown";
}

bool ParseSettleReason(std::string_view name, SettleReason* out) {
  static constexpr SettleReason kAll[] = {SettleReason::kNone, SettleReason::kSettled,
                                          SettleReason::kMaxTime, SettleReason::kInterrupted};
  return ParseByName(name, kAll, out);
}

}  // namespace dem
