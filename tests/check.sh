#!/usr/bin/env bash
# The checks CI runs, in order: the layer contracts, lint, format, types, the fast tests, the process tests.
#
#   bash tests/check.sh            everything (after `pip install -e '.[test]'`)
#   bash tests/check.sh fast       the static checks and the fast tests only (no process is started)
#
# Every step runs even when an earlier one failed; the summary names the failed ones and the exit code
# is 1 if any failed. Extra arguments after `fast` / `all` go to both pytest runs (e.g. -x, -k NAME).
set -uo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-$(command -v python || command -v python3)}
what=${1:-all}
[ $# -gt 0 ] && shift
case $what in all | fast) ;; *) echo "usage: bash tests/check.sh [all|fast] [pytest arguments]" >&2; exit 2 ;; esac

failed=()
step() {
    echo "+ ${*@Q}"
    "$@" || failed+=("$*")
}

step "$PY" -c "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
step "$PY" -m ruff check .
step "$PY" -m ruff format --check .
step "$PY" -m mypy
step "$PY" -m pytest -m "not process" "$@"
[ "$what" = all ] && step "$PY" -m pytest -m process "$@"

if [ ${#failed[@]} -gt 0 ]; then
    printf 'FAILED: %s\n' "${failed[@]}"
    exit 1
fi
echo "all checks passed"
