// What no worker runs, whatever asks for it (a flume case at demd, a scene file, a case file):
// checked before anything is allocated, the estimate and the limit in the refusal.
#ifndef DEMSVC_MODEL_LIMITS_H_
#define DEMSVC_MODEL_LIMITS_H_

namespace dem {

// A flume case's resident memory per sphere: 72 MB at 56k spheres (medium 45/30) measured,
// rounded up.
inline constexpr double kBytesPerSphere = 1500;
// At most 1e7 spheres (about 15 GB) and 1e13 sphere-steps (23 days on one thread at 5e6
// sphere-steps/s; the flume's paper preset at 45/30 is 3e12).
inline constexpr double kMaxSpheres = 1e7;
inline constexpr double kMaxSphereSteps = 1e13;

}  // namespace dem

#endif  // DEMSVC_MODEL_LIMITS_H_
