// The native fast path's main for the multi-learner loop (hdl.multi.loop.MultiLoop behind
// multi_top.v's input registers): the runs are taken LEARNERS at a time, one a learner
// slot, each slot configured and all started together; each run's trace records are
// written to a file of its own. The run lines and trace files are loop_main.cpp's
// (run_io.h); the report line adds the run's slot and LEARNERS.
//
// Usage: multi_sim [RUNS]     (RUNS: a file, or standard input when absent or "-")
//
// RUNS: one run a line, "learner seed_state world_seed_state nc steps path" (see
// run_io.h). The slots a last group leaves empty get learner code 3, which the loop
// refuses (it takes no step there).
//
// For each run one line of JSON on standard output, in the order of the runs:
//   {"path": .., "steps": records written, "slot": its learner slot, "learners": LEARNERS,
//    "clocks": the clock
//    of its last record, counted from the first clock the loop runs (0), "sim_s",
//    "cpu_s": its group's seconds (wall, CPU) over the group's runs, "status":
//    "ok"|"stalled"}
// Exit status: 0, or 1 if a run stalled, 2 on bad input (with a message on stderr).

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include "verilated.h"
#include "Vmulti_top.h"
#include "loop_layout.h"   // RECORD_WORDS, TRACE_VALID(top), copy_record
#include "run_io.h"        // Run, open_runs, next_run, cpu_seconds, open_trace, close_trace

// clocks without a record that a run still wants: the group is stopped (a slot whose run
// is done goes on stepping, so its records do not count)
static const uint64_t TIMEOUT = 4096 * LEARNERS;

static void tick(Vmulti_top* top) {
    top->clk = 0;
    top->eval();
    top->clk = 1;
    top->eval();
}

static void set_config(Vmulti_top* top, unsigned learner, uint32_t seed, uint32_t world_seed,
                       uint32_t nc) {
    uint64_t low = (uint64_t)learner | (uint64_t)seed << 2 | (uint64_t)world_seed << 33;
    top->cfg[0] = (uint32_t)low;
    top->cfg[1] = (uint32_t)(low >> 32);
    top->cfg[2] = nc;
}

struct Result {
    uint64_t steps = 0, clocks = 0;
};

// One group of up to LEARNERS runs, from reset; fills results (one per run).
static void simulate(Vmulti_top* top, const std::vector<Run>& runs, std::vector<Result>& res,
                     std::vector<std::vector<uint32_t>>& records) {
    size_t n = runs.size();
    res.assign(n, Result());
    records.assign(n, std::vector<uint32_t>());
    for (size_t i = 0; i < n; ++i) records[i].reserve(runs[i].steps * RECORD_WORDS);
    top->cfg_we = 0;
    top->start = 0;
    top->rst = 1;
    tick(top);
    tick(top);
    top->rst = 0;
    for (unsigned i = 0; i < LEARNERS; ++i) {
        top->cfg_we = 1;
        top->cfg_addr = i;
        if (i < n)
            set_config(top, runs[i].learner, runs[i].seed, runs[i].world_seed, runs[i].nc);
        else
            set_config(top, 3, 1, 1, 1);
        tick(top);
    }
    top->cfg_we = 0;
    top->start = 1;
    for (uint64_t wait = 0; !top->running; ++wait) {
        if (wait > 4 * LEARNERS + 8) return;
        tick(top);
    }
    size_t left = 0;
    for (size_t i = 0; i < n; ++i) left += runs[i].steps > 0;
    uint64_t clock = 0, wanted = 0;     // wanted: the clock of the last record kept
    uint32_t words[RECORD_WORDS];
    while (left) {
        top->clk = 0;
        top->eval();
        if (TRACE_VALID(top)) {
            unsigned slot = top->trace_learner;
            if (slot < n && res[slot].steps < runs[slot].steps) {
                copy_record(top, words);
                records[slot].insert(records[slot].end(), words, words + RECORD_WORDS);
                res[slot].clocks = wanted = clock;
                if (++res[slot].steps == runs[slot].steps) --left;
            }
        }
        if (clock - wanted > TIMEOUT) break;
        top->clk = 1;
        top->eval();
        ++clock;
    }
}

int main(int argc, char** argv) {
    FILE* in = open_runs(argc, argv);
    if (!in) return 2;
    std::vector<Run> all;
    unsigned lineno = 0;
    Run one;
    int got;
    while ((got = next_run(in, argv[0], lineno, one)) > 0) all.push_back(one);
    if (got < 0) return 2;
    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<Vmulti_top>(context.get());
    int status = 0;
    for (size_t g = 0; g < all.size(); g += LEARNERS) {
        std::vector<Run> group(all.begin() + g,
                               all.begin() + std::min(all.size(), g + LEARNERS));
        std::vector<Result> res;
        std::vector<std::vector<uint32_t>> records;
        auto t0 = std::chrono::steady_clock::now();
        double c0 = cpu_seconds();
        simulate(top.get(), group, res, records);
        double seconds = std::chrono::duration<double>(
            std::chrono::steady_clock::now() - t0).count() / group.size();
        double cpu = (cpu_seconds() - c0) / group.size();
        for (size_t i = 0; i < group.size(); ++i) {
            const Run& run = group[i];
            FILE* out = open_trace(argv[0], run);
            if (!out) return 2;
            std::fwrite(records[i].data(), sizeof(uint32_t), records[i].size(), out);
            if (!close_trace(argv[0], out, run)) return 2;
            bool ok = res[i].steps == run.steps;
            if (!ok) status = 1;
            std::printf("{\"path\": \"%s\", \"steps\": %" PRIu64 ", \"slot\": %zu, "
                        "\"learners\": %d, "
                        "\"clocks\": %" PRIu64 ", \"sim_s\": %.6f, \"cpu_s\": %.6f, "
                        "\"status\": \"%s\"}\n", run.path.c_str(), res[i].steps, i,
                        LEARNERS, res[i].clocks, seconds, cpu, ok ? "ok" : "stalled");
        }
        std::fflush(stdout);
    }
    top->final();
    return status;
}
