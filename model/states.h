// The words of a case's life, each an enum with one spelling (issue 19: states were ints in
// SQL, phases had three spellings, and "cancelled" meant both a user's cancel and a worker's
// hand-back). Name() gives the spelling every file, message and API field uses; Parse*() reads
// it back (false for any other text).
#ifndef DEMSVC_MODEL_STATES_H_
#define DEMSVC_MODEL_STATES_H_

#include <string_view>

namespace dem {

// Where a case stands in the queue. The numbers are the API's JobState values and the store's
// `state` column: they never change.
enum class CaseState { kQueued = 1, kRunning = 2, kSucceeded = 3, kFailed = 4, kCancelled = 5 };
const char* Name(CaseState s);  // "queued", "running", "succeeded", "failed", "cancelled"
bool ParseCaseState(std::string_view name, CaseState* out);
// Succeeded, failed or cancelled: nothing more happens to the case.
bool IsFinal(CaseState s);

// What a running case's worker is doing (Progress.phase).
enum class Phase { kStarting, kSettling, kRunning, kUploading };
const char* Name(Phase p);  // "starting", "settling", "running", "uploading"
bool ParsePhase(std::string_view name, Phase* out);

// Why a run (a scene's or a case's) ended. kInterrupted: its caller asked it to stop (a
// user's cancel or a worker handing the case back: the caller knows which, the run does
// not); no result is written then.
enum class StopReason { kAtRest, kMaxTime, kEndTime, kInterrupted };
const char* Name(StopReason r);  // "at_rest", "max_time", "end_time", "interrupted"
bool ParseStopReason(std::string_view name, StopReason* out);

// Why settling ended; kNone for a scene without a settle stage.
enum class SettleReason { kNone, kSettled, kMaxTime, kInterrupted };
const char* Name(SettleReason r);  // "", "settled", "max_time", "interrupted"
bool ParseSettleReason(std::string_view name, SettleReason* out);

}  // namespace dem

#endif  // DEMSVC_MODEL_STATES_H_
