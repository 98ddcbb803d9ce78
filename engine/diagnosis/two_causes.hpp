#pragma once
// Two causes at once. Each candidate is fitted alone, so where two effects are hidden together
// each alone explains only part of the discrepancy, or stands in for the other as well. When the
// baseline is off and the best candidate beats noise on the held-out cases, it is switched on
// together (combined_effect) with the candidate whose own fit gained most on the training cases
// (on the held-out cases the best one's missing effect can hide the other's gain): at their own
// fitted values and at each one's half-way back to its baseline values (fitted alone, each
// overshoots for the other), on the training cases, the best of these held out like any
// candidate. Both are named together
// (Verdict::causes_together) when the pair explains the discrepancy and beats the best single
// candidate over every case by improvement_z (as a first cause must beat the baseline), with 2
// per extra parameter: a second cause must earn its parameters. Two look-alike candidates gain
// nothing together and stay as they were. The pair decision gets no replicates: more looks at a
// pair whose partner also makes up for the best one's coarse fit let false pairs through.
#include "diagnosis/sequential.hpp"

namespace granary::diagnosis {

// Tries the pair where called for (above) and redraws the verdict; leaves report.pair,
// report.pair_vs_best_z and a "pair_vs_best" decision (its runs_added: what the pair cost) set. Runs nothing when not called for, or
// when its runs would take the diagnosis past run_budget (the summary then says what it needs).
void try_two_causes(const SequentialContext& context, DiagnosisReport& report);

}  // namespace granary::diagnosis
