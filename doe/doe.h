// The design-of-experiments engine, namespace sprawl::doe: what the CLI wires the physics into.
//
//   Study s = load_study("study.json", validate_path);   // doe/study.h: read + validate
//   run_study(s, evaluate, {jobs, quiet, out_dir});       // doe/runner.h: journal, resume, tables
//   auto a = analyze_file(out_dir + "/results.json");     // doe/analysis.h: ANOVA, effects
//   std::cout << analysis_text(a);
//
// Design generators on their own are in doe/designs.h, the table formats in doe/results.h and
// the journal in doe/journal.h. Nothing here knows about physics: an Evaluator turns a
// RunRequest into a RunRecord.
#pragma once

#include "doe/analysis.h"
#include "doe/designs.h"
#include "doe/results.h"
#include "doe/runner.h"
#include "doe/study.h"
