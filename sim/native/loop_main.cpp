// The native fast path's main: the Verilated closed loop (hdl.world.closed_loop.ClosedLoop built
// with nc=None, behind loop_top.v's input registers) run for whole runs with no Python per
// step, each run's trace records written to a file of its own.
//
// Usage: loop_sim [RUNS]     (RUNS: a file, or standard input when absent or "-")
//
// RUNS: one run a line, "learner seed_state world_seed_state nc steps path"; the trace
// file: a line of JSON, then the records (run_io.h describes both). A run that stops early
// (no record for TIMEOUT clocks) leaves fewer records than "steps".
//
// For each run one line of JSON on standard output:
//   {"path": .., "steps": records written, "clocks": clocks from the end of reset to the
//    last record's transfer, "sim_s": seconds (wall) in the simulation, "cpu_s": CPU seconds
//    of the process meanwhile, "status": "ok"|"stalled"}
// Exit status: 0, or 1 if a run stalled, 2 on bad input (with a message on stderr).

#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include "verilated.h"
#include "Vloop_top.h"
#include "loop_layout.h"   // RECORD_WORDS, TRACE_VALID(top), copy_record
#include "run_io.h"        // Run, open_runs, next_run, cpu_seconds, open_trace, close_trace

static const uint64_t TIMEOUT = 4096;       // clocks without a record: the loop stopped
static const size_t BUFFER_RECORDS = 8192;  // records per fwrite

// Returns the records written; sets clocks, seconds (wall) and cpu (this process's CPU).
static uint64_t simulate(Vloop_top* top, const Run& run, FILE* out, uint64_t& clocks,
                         double& seconds, double& cpu) {
    std::vector<uint32_t> buffer(BUFFER_RECORDS * RECORD_WORDS);
    auto t0 = std::chrono::steady_clock::now();
    double c0 = cpu_seconds();
    top->learner = run.learner;
    top->seed = run.seed;
    top->world_seed = run.world_seed;
    top->nc = run.nc;
    // Reset: every register to its reset value, as at power-up. loop_top registers rst and
    // the settings, so the loop sees them a clock late: two clocks with rst high, then one
    // with it low in which the loop is still in reset; the run starts on the clock after.
    top->rst = 1;
    for (int i = 0; i < 3; ++i) {
        if (i == 2) top->rst = 0;
        top->clk = 0;
        top->eval();
        top->clk = 1;
        top->eval();
    }
    uint64_t n = 0, idle = 0, held = 0;
    clocks = 0;
    while (n < run.steps) {
        top->clk = 0;
        top->eval();
        // the trace is always ready: a valid record is transferred on this rising edge
        if (TRACE_VALID(top)) {
            copy_record(top, &buffer[held * RECORD_WORDS]);
            ++n;
            idle = 0;
            if (++held == BUFFER_RECORDS) {
                std::fwrite(buffer.data(), sizeof(uint32_t), held * RECORD_WORDS, out);
                held = 0;
            }
        } else if (++idle > TIMEOUT) {
            break;
        }
        top->clk = 1;
        top->eval();
        ++clocks;
    }
    if (held)
        std::fwrite(buffer.data(), sizeof(uint32_t), held * RECORD_WORDS, out);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu = cpu_seconds() - c0;
    return n;
}

int main(int argc, char** argv) {
    FILE* runs = open_runs(argc, argv);
    if (!runs) return 2;
    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<Vloop_top>(context.get());
    int status = 0;
    unsigned lineno = 0;
    Run run;
    int got;
    while ((got = next_run(runs, argv[0], lineno, run)) > 0) {
        FILE* out = open_trace(argv[0], run);
        if (!out) return 2;
        uint64_t clocks;
        double seconds, cpu;
        uint64_t n = simulate(top.get(), run, out, clocks, seconds, cpu);
        if (!close_trace(argv[0], out, run)) return 2;
        bool ok = n == run.steps;
        if (!ok) status = 1;
        std::printf("{\"path\": \"%s\", \"steps\": %" PRIu64 ", \"clocks\": %" PRIu64
                    ", \"sim_s\": %.6f, \"cpu_s\": %.6f, \"status\": \"%s\"}\n",
                    run.path.c_str(), n, clocks, seconds, cpu, ok ? "ok" : "stalled");
        std::fflush(stdout);
    }
    if (got < 0) return 2;
    top->final();
    return status;
}
