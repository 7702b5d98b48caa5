#!/bin/sh
# Cross-check of `tmpnav validate` against KCL's VAL on the plans the tests produce.
#   TMPNAV_DUMP_PLANS=/tmp/dump cargo test -p tmpnav-task
#   sh crates/task/tests/val_check.sh /tmp/dump path/to/Validate path/to/tmpnav
# For every NAME.plan: VAL must say "Plan valid" and its final value must equal the metric
# `tmpnav validate` prints (to 1e-3 relative: VAL prints about 6 significant digits).
dir=$1; val=$2; tmpnav=$3
ok=0; bad=0
for plan in "$dir"/*.plan; do
  n=${plan%.plan}
  out=$("$val" -t 0.001 "$n.domain.pddl" "$n.problem.pddl" "$plan" 2>&1)
  ours=$("$tmpnav" validate --domain "$n.domain.pddl" --problem "$n.problem.pddl" --plan "$plan" 2>&1 | awk '{print $4}')
  theirs=$(echo "$out" | grep "Final value" | awk '{print $3}')
  if echo "$out" | grep -q "Plan valid" && \
     awk -v a="$theirs" -v b="$ours" 'BEGIN { d = a - b; if (d < 0) d = -d; m = (a < 0 ? -a : a); if (m < 1) m = 1; exit !(d <= 1e-3 * m) }'; then
    ok=$((ok + 1))
  else
    bad=$((bad + 1)); echo "DISAGREE $(basename "$n"): VAL ${theirs:-rejects} ours ${ours}"
  fi
done
echo "agree: $ok disagree: $bad"
[ "$bad" -eq 0 ]
