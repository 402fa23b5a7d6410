# Writes the version header recorded in every result (run at build time, not configure time,
# so that an incremental build records the commit it was built from):
#   cmake -DSOURCE_DIR=... -DOUT=.../demsvc_version.h -DBASE=0.1.0 [-DOVERRIDE=...] [-DGIT=git]
#         -P version.cmake
# The version is OVERRIDE when given (builds without a checkout, e.g. the container image),
# else BASE+`git describe --always --dirty --tags`, else BASE. The header is rewritten only
# when its text changes, so an unchanged version recompiles nothing.
set(version "${BASE}")
if(OVERRIDE)
  set(version "${OVERRIDE}")
elseif(GIT AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT}" describe --always --dirty --tags
                  WORKING_DIRECTORY "${SOURCE_DIR}" OUTPUT_VARIABLE described
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(described)
    set(version "${BASE}+${described}")
  endif()
endif()
set(text "// Generated at build time by worker/version.cmake.\n#define DEMSVC_VERSION \"${version}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
