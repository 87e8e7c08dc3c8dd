#!/usr/bin/env bash
# Reproduce the paper's simulation section through the SIL graph (see --help):
# Case 1 (ABFTSMC), BOSMC, Case 1c (ABFTSMC clipped), Case 2 (CABFTSMC), Case 2 on the
# long profile and a sensitivity sweep, one run after the other; then the report with
# figures in docs/reproduction/ (or --out DIR).
#   scripts/reproduce.sh                          # everything (about 6-8 min here)
#   scripts/reproduce.sh --quick --skip-sweep --out /tmp/repro
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
export MPLBACKEND=Agg
# The report goes to docs/reproduction/, the recorded runs to runs/ (not tracked).
defaults=()
case " $* " in *" --out "*|*" --out="*) ;; *) defaults+=(--out "$RLV_ROOT/docs/reproduction") ;; esac
case " $* " in
    *" --work-dir "*|*" --work-dir="*) ;;
    *) defaults+=(--work-dir "$RLV_ROOT/runs/reproduction-$(date -u +%Y%m%dT%H%M%SZ)") ;;
esac
rlv_exec rlv_experiments reproduce "${defaults[@]}" "$@"
