#!/usr/bin/env bash
# Mutation testing of pcontrol's core, bounded (docs/testing.md).
#
#   scripts/mutation.sh                          core modules changed since main's merge-base
#   scripts/mutation.sh pcontrol/distribution    a folder, or module files
#   scripts/mutation.sh --recheck pcontrol/distribution/qp.py
#   scripts/mutation.sh --recheck-own pcontrol/model/state.py
#
# Each run copies the project to $MUTATION_WORK (default mutants/work, git-ignored), limits
# its [tool.mutmut] to the modules given and their subpackage's tests, gives it the
# verdicts recorded in docs/mutation-verdicts.json for the functions whose source is
# unchanged, and runs `mutmut run` there at low priority on the mutants left without a
# verdict, stopped after $MUTATION_TIMEOUT seconds (default 1800). The verdicts so far are
# added to docs/mutation-verdicts.json (commit it: the next run, on any machine, goes on
# from there). The summary gives per module the killed, equivalent (listed in
# docs/testing.md) and surviving mutants and the score over the non-equivalent ones; the
# survivors' diffs go to mutants/results/pcontrol/.../<module>.py.survivors. Exit status 1
# when a survivor is not explained in docs/testing.md.
#
# Options: --base REF (changes since REF's merge-base, default main), --recheck (re-run
# every survivor against the whole selection, not only the tests that called the mutated
# function), --recheck-own (the same against each module's own test files,
# tests/<subpackage>/test_<module>*.py: much faster), --retry-survivors (run the recorded
# survivors again, after tests were added), --fresh (ignore the record: every mutant runs),
# --children N (mutmut workers, default 1). The environment's python is .venv/bin/python
# unless $PYTHON is set.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

python=${PYTHON:-$root/.venv/bin/python}
work=${MUTATION_WORK:-$root/mutants/work}
timeout=${MUTATION_TIMEOUT:-1800}
base=main
recheck=0
recheck_args=()
children=1
seed_args=()
fresh=0
paths=()
while [ $# -gt 0 ]; do
  case "$1" in
    --base) base=$2; shift 2 ;;
    --recheck) recheck=1; shift ;;
    --recheck-own) recheck=1; recheck_args=(--own-tests); shift ;;
    --children) children=$2; shift 2 ;;
    --retry-survivors) seed_args=(--retry-survivors); shift ;;
    --fresh) fresh=1; shift ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    *) paths+=("$1"); shift ;;
  esac
done

mapfile -t modules < <("$python" scripts/mutation_tools.py modules --base "$base" ${paths[@]+"${paths[@]}"})
if [ ${#modules[@]} -eq 0 ]; then
  echo "mutation: no core module to mutate (none changed since $base's merge-base)"
  exit 0
fi
echo "== mutating ${#modules[@]} module(s): ${modules[*]}"
"$python" scripts/mutation_tools.py prepare "$work" "${modules[@]}"
if [ "$fresh" -eq 0 ]; then
  "$python" scripts/mutation_tools.py seed "$work" "${modules[@]}" ${seed_args[@]+"${seed_args[@]}"}
fi

# numba's cache outside the work copy, keyed on the (fixed) path of its kernels: one compile
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$root/mutants/numba-cache}
cd "$work"
# the spinner's lines (carriage returns) go to the log only
set +e
nice -n 19 timeout -s INT -k 60 "$timeout" "$python" "$root/scripts/mutation_tools.py" mutmut run --max-children "$children" 2>&1 \
  | tee "$root/mutants/mutmut.log" | tr '\r' '\n' | grep --line-buffered -v '^[⠋⠙⠹⠸⠼⠴⠦⠧⠇⠏]'
status=${PIPESTATUS[0]}
set -e
if [ "$status" -eq 124 ]; then
  echo "mutation: stopped after ${timeout} s; the mutants not run are counted as such"
elif [ "$status" -ne 0 ]; then
  echo "mutation: mutmut failed (exit $status)" >&2
  exit "$status"
fi
cd "$root"
if [ "$recheck" -eq 1 ]; then
  nice -n 19 "$python" scripts/mutation_tools.py recheck "$work" ${recheck_args[@]+"${recheck_args[@]}"}
fi
results=${MUTATION_RESULTS:-$root/mutants/results}
"$python" scripts/mutation_tools.py save "$work" "$results"
"$python" scripts/mutation_tools.py record "$work"
echo "== this run (survivors' diffs: $results/pcontrol/.../<module>.py.survivors)"
"$python" scripts/mutation_tools.py summary "$work/mutants"
