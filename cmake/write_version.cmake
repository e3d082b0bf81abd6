# Writes generated/seeddem/version.hpp with the `git describe` of the source
# tree at build time (a custom target runs this before every build), so a
# binary and its summary.json name the commit it was built from; with the
# describe taken at configure time a binary built later named an older
# commit. configure_file rewrites the header only when the text changes, so
# an unchanged tree recompiles nothing.
#   cmake -DSRC=... -DIN=version.hpp.in -DOUT=.../version.hpp -DPROJECT_VERSION=... -P
execute_process(COMMAND git -C ${SRC} describe --always --dirty --tags
                OUTPUT_VARIABLE SEEDDEM_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT SEEDDEM_GIT_DESCRIBE)
  set(SEEDDEM_GIT_DESCRIBE "unknown")
endif()
configure_file(${IN} ${OUT} @ONLY)
