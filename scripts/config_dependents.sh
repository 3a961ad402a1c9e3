#!/bin/sh
# Prints the engine sources (.cpp) whose object depends on the module flags: those that use a
# module macro (GCTURB_<FLAG> for each FLAG given, GCTURB_SETUP_NAME, GCTURB_BUILD_FLAGS)
# or a generated header, or include, directly or through other headers, src/config.hpp (other
# GCTURB_ names, the environment variables such as GCTURB_MEMORY_AVAILABLE, do not count). The
# Makefile compiles these once per setup and every other source once for all setups
# (build/common), since the flags cannot change their object code.
# Usage: scripts/config_dependents.sh "FLAG ..." DIR... (the Makefile's FLAGS, the source folders)
set -eu
macros="GCTURB_\\($(printf '%s\\|' $1)SETUP_NAME\\|BUILD_FLAGS\\)\\b"
shift
files=$(find "$@" -name '*.cpp' -o -name '*.hpp' | sort)
dependent=$(grep -l "$macros\|generated/" $files 2>/dev/null || true)
dependent="$dependent src/config.hpp"
while :; do
  patterns=$(for f in $dependent; do case $f in src/*) echo "#include \"${f#src/}\""; esac; echo "#include \"$f\""; done)
  grown=$(printf '%s\n' "$patterns" | grep -l -F -f - $files 2>/dev/null || true)
  all=$(printf '%s\n' $dependent $grown | sort -u)
  [ "$all" = "$(printf '%s\n' $dependent | sort -u)" ] && break
  dependent=$all
done
printf '%s\n' $dependent | grep '\.cpp$' || true
