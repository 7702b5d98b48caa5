#!/bin/sh
# Seed the (git-ignored) working corpora from the repository's PDDL files. Idempotent:
# libFuzzer names its own additions by content hash, these keep their paths' names.
set -eu
cd "$(dirname "$0")"
mkdir -p corpus/parse_domain corpus/parse_problem corpus/parse_plan
for f in ../crates/pddl/tests/corpus/*/*.pddl ../domains/*.pddl; do
    cp "$f" "corpus/parse_domain/seed-$(echo "$f" | tr '/.' '__')"
done
for f in ../crates/pddl/tests/corpus/*/p*.pddl ../crates/pddl/tests/corpus/malformed/*.pddl ../domains/office/*.pddl; do
    cp "$f" "corpus/parse_problem/seed-$(echo "$f" | tr '/.' '__')"
done
printf '0.000: (goto_region r s c4) [100.000]\n100.001: (collect_document r c4) [20.000]\n' \
    > corpus/parse_plan/seed-temporal
printf '(pick-up a)\n(stack a b)\n; cost = 2 (unit cost)\n' > corpus/parse_plan/seed-sequential
printf '0: (move a b)\n1: (move b c)\n' > corpus/parse_plan/seed-integer-times
