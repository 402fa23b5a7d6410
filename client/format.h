// How demctl prints: case lines, progress bars, the deposit table, CSV and JSON.
#ifndef DEMSVC_CLIENT_FORMAT_H_
#define DEMSVC_CLIENT_FORMAT_H_

#include <google/protobuf/message.h>

#include <string>
#include <vector>

#include "dem/v1/job.pb.h"
#include "dem/v1/job_service.pb.h"

namespace dem::cli {

std::string StateName(v1::JobState s);  // "queued", "running", ...
bool StateFromName(const std::string& name, v1::JobState* s);
// "45 deg / 30 % stone, replicate 0, preset quick"; a scene case:
// 'scene "chute" (1 files), default_interaction.sliding_friction=0.4'
std::string Describe(const v1::CaseSpec& s);
// A scene sweep's case: its varied fields' values, "field=value ..." by field.
std::string SceneValues(const v1::CaseSpec& s);
// One line: id, state, coordinates, progress or error.
std::string CaseLine(const v1::Case& c);
std::string SweepLine(const v1::Sweep& s);
// "[#######-------]  45 % settling, ETA <= 1 min 20 s"
std::string ProgressBar(const v1::Progress& p, int width);
std::string HumanDuration(double s);
// The headline scalars of the deposit (the table's `summary` rows), one per line with units.
std::string DepositTable(const v1::DepositResult& r);
// A scene case's scalars (all of them, by name) and its stop reason, one per line.
std::string SceneTable(const v1::DepositResult& r);
// The result's columns of --csv: stop_reason, settle_reason, then every scalar of the result
// table (model/result_scalars.h) in its order.
std::vector<std::string> ScalarColumns();
// A scalar by name: the scalars map, else the message's own field of that name; NaN if neither.
double ScalarOf(const v1::DepositResult& r, const std::string& name);
// A column's text: the reason strings, or the scalar to 10 significant digits ("" if NaN).
std::string ScalarValue(const v1::DepositResult& r, const std::string& column);
// snake_case JSON, every field present.
std::string ToJson(const google::protobuf::Message& m);
// The same with "id" as the object's first member (for objects whose id sits deeper).
std::string ToJsonWithId(const google::protobuf::Message& m, const std::string& id);

}  // namespace dem::cli

#endif  // DEMSVC_CLIENT_FORMAT_H_
