#!/usr/bin/env bash
# The dependency rule of the layout (README, Layout): every project include of a layer names a layer it may use.
#   vocabulary  host/morphcl/*.hpp, host/core/        nothing of ours but the vocabulary
#   solvers     solvers/                               the vocabulary
#   runtime     host/morphcl/runtime/, host/runtime/   the vocabulary
#   io          host/morphcl/io/, host/io/             the vocabulary
#   methods     host/morphcl/methods/, host/methods/   the vocabulary, runtime, solvers
#   cli         host/cli/                              every layer
# Prints each include that breaks the rule, with its file and line, and exits 1 if there is one.
set -euo pipefail
cd "$(dirname "$0")/.."

# The layer of an include's target ("morphcl/x.hpp" is the vocabulary; "morphcl/L/x.hpp" and "L/x.hpp" are L).
layer_of_include() {
  case "$1" in
    morphcl/solvers/*) echo solvers ;;
    morphcl/runtime/* | runtime/*) echo runtime ;;
    morphcl/io/* | io/*) echo io ;;
    morphcl/methods/* | methods/*) echo methods ;;
    cli/*) echo cli ;;
    core/* | morphcl/*) echo vocabulary ;;
    *) echo other ;;
  esac
}

allowed() {  # allowed LAYER TARGET_LAYER
  local layer=$1 target=$2
  [ "$target" = other ] || [ "$target" = vocabulary ] || [ "$target" = "$layer" ] && return 0
  case "$layer" in
    methods) [ "$target" = runtime ] || [ "$target" = solvers ] ;;
    cli) return 0 ;;
    *) return 1 ;;
  esac
}

check() {  # check LAYER FILES...
  local layer=$1
  shift
  for file in "$@"; do
    [ -f "$file" ] || continue
    while IFS=: read -r line include; do
      target=$(layer_of_include "$include")
      if ! allowed "$layer" "$target"; then
        echo "$file:$line: the $layer layer includes $include (the $target layer)"
        bad=1
      fi
    done < <(grep -n -o -E '#include [<"][^>"]+[>"]' "$file" | sed -E 's/#include [<"]([^>"]+)[>"]/\1/')
  done
}

bad=0
shopt -s nullglob
check vocabulary host/morphcl/*.hpp host/core/*
check solvers solvers/*.cpp solvers/morphcl/solvers/*
check runtime host/morphcl/runtime/* host/runtime/*
check io host/morphcl/io/* host/io/*
check methods host/morphcl/methods/* host/methods/*
check cli host/cli/*
if [ "$bad" -ne 0 ]; then
  echo "check_layers: includes that break the dependency rule (README, Layout)" >&2
  exit 1
fi
echo "check_layers: every include of host/ and solvers/ keeps the dependency rule"
