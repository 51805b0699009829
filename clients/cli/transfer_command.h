// `trajlib transfer SRC[,SRC...] --terrain T --name OUT [--replace] [--algorithm 1|2]`: dog
// libraries transferred onto a stored terrain (thesis 4.4, Algorithm 1; 4.5, Algorithm 2);
// `trajlib transfer basis [--terrains A,B]`: the PCA basis the transfer compares local features
// in; `trajlib transfer batch SRC[,SRC...] --terrains T1,...`: a batch transfer (and search) onto
// many terrains; `trajlib transfer jobs`: the server's transfer jobs; `trajlib search OUT
// --start x,y,yaw --goal x,y --name PATH`: the topological-graph search over a transferred
// library (4.4.1).
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// Adds `transfer` to `app`. SRC "basis" fits the basis (Client::FitTransferBasis; --terrains:
/// stored terrains to fit on, default the stored basis or the server's own) and prints its
/// components kept and energy curve (--json {"name", "version", "components", "energy",
/// "training_features", "terrains", "energy_target", "seconds"}). Otherwise SRC lists source
/// libraries (Client::TransferLibraries) and --terrain and --name are required; prints
/// {"library", "source_steps", "matches": [{"source", "trajectory" (id string), "step", "x", "y",
/// "yaw", "error"}], "discarded", "unplaceable", "version", "seconds"} with --json, else a summary
/// line and a line per match. --algorithm 2 (default 1) adds to each match "match" (its index
/// among its step's), "foot_error", "clearance_margin" (m; null: no swept volume), "modified",
/// "deltas" (m per stance), "fallback", and to the whole "algorithm" 2, "modified" and
/// "fallbacks" (matches modified, chosen by the variance fallback); "discarded" then counts the
/// steps without a match. On a terminal a progress line shows the server's stage; Ctrl-C
/// cancels the transfer on the server (nothing is stored; exit status 1, CANCELLED), a second
/// Ctrl-C ends the program at once.
///
/// SRC "batch" and the sources (Client::TransferBatch): --terrains required, --prefix (default:
/// the first source), --algorithm, --start T=x,y,yaw and --goal T=x,y per terrain, --no-search,
/// --replace. On a terminal a progress bar (terrains done, steps matched, time left); Ctrl-C
/// cancels: the finished terrains stay stored and the table says which (exit status 0). Prints
/// a table, a row per terrain (matches, path found, steps demonstrated/planned, seconds,
/// status), or with --json {"rows": [{"terrain", "library", "version", "source_steps",
/// "matches", "discarded", "searched", "found", "path_library", "path_version",
/// "demonstrated", "planned", "seconds", "status", "error"}], "terrains_done", "cancelled",
/// "threads", "seconds"}. SRC "jobs" (Client::TransferJobs): a table of the jobs, or with
/// --json {"jobs": [{"client", "request" (id strings), "op", "stage", "done", "total",
/// "terrains_done", "terrains_total", "steps_matched", "started_unix_ms", "finished_unix_ms",
/// "status", "cancelled"}]}.
Command TransferCommand(CLI::App& app);

/// Adds `search` to `app` (Client::SearchTransferred). Prints {"library", "found", "steps",
/// "demonstrated", "planned", "cost", "gap_plans", "trajectories", "version", "seconds"} with
/// --json, else one line; a path not found is not an error (found false, nothing stored).
/// Progress and Ctrl-C as `transfer`.
Command SearchCommand(CLI::App& app);

}  // namespace trajlib::cli
