// The native fast path's main for the multi-learner loop (hdl.multi_loop.MultiLoop behind
// multi_top.v's input registers): the runs are taken LEARNERS at a time, one a learner
// slot, each slot configured and all started together; each run's trace records are
// written to a file of its own, in loop_main.cpp's format (the same run lines, the same
// trace file, the same report line per run).
//
// Usage: multi_sim [RUNS]     (RUNS: a file, or standard input when absent or "-")
//
// RUNS: one run a line, "learner seed_state world_seed_state nc steps path" (see
// loop_main.cpp). The slots a last group leaves empty get learner code 3, which the loop
// refuses (it takes no step there).
//
// For each run one line of JSON on standard output, in the order of the runs:
//   {"path": .., "steps": records written, "slot": its learner slot, "learners": LEARNERS,
//    "clocks": the clock
//    of its last record, counted from the first clock the loop runs (0), "sim_s",
//    "cpu_s": its group's seconds (wall, CPU) over the group's runs, "status":
//    "ok"|"stalled"}
// Exit status: 0, or 1 if a run stalled, 2 on bad input (with a message on stderr).

#include <chrono>
#include <cinttypes>
#include <ctime>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "verilated.h"
#include "Vmulti_top.h"
#include "loop_layout.h"   // LAYOUT_JSON, RECORD_WORDS, TRACE_VALID(top), copy_record

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the trace file's words are little-endian, written as the host holds them");

static const uint64_t TIMEOUT = 4096 * LEARNERS;   // clocks without any record: stopped

struct Run {
    unsigned learner;
    uint32_t seed, world_seed, nc;
    uint64_t steps;
    std::string path;
};

static bool parse_line(const char* line, Run& run) {
    char path[4096];
    unsigned long long seed, world_seed, nc, steps;
    unsigned learner;
    if (std::sscanf(line, "%u %llu %llu %llu %llu %4095s", &learner, &seed, &world_seed, &nc,
                    &steps, path) != 6)
        return false;
    if (learner > 3 || seed >> 31 || world_seed >> 31 || nc < 1 || nc > 0xFFFFFFFFull)
        return false;
    run = Run{learner, (uint32_t)seed, (uint32_t)world_seed, (uint32_t)nc,
              (uint64_t)steps, path};
    return true;
}

static double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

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
    uint64_t clock = 0, idle = 0;
    uint32_t words[RECORD_WORDS];
    while (left) {
        top->clk = 0;
        top->eval();
        if (TRACE_VALID(top)) {
            idle = 0;
            unsigned slot = top->trace_learner;
            if (slot < n && res[slot].steps < runs[slot].steps) {
                copy_record(top, words);
                records[slot].insert(records[slot].end(), words, words + RECORD_WORDS);
                res[slot].clocks = clock;
                if (++res[slot].steps == runs[slot].steps) --left;
            }
        } else if (++idle > TIMEOUT) {
            break;
        }
        top->clk = 1;
        top->eval();
        ++clock;
    }
}

int main(int argc, char** argv) {
    FILE* in = stdin;
    if (argc > 2) {
        std::fprintf(stderr, "usage: %s [RUNS]\n", argv[0]);
        return 2;
    }
    if (argc == 2 && std::strcmp(argv[1], "-") != 0) {
        in = std::fopen(argv[1], "r");
        if (!in) {
            std::fprintf(stderr, "%s: cannot open %s\n", argv[0], argv[1]);
            return 2;
        }
    }
    std::vector<Run> all;
    char line[8192];
    unsigned lineno = 0;
    while (std::fgets(line, sizeof line, in)) {
        ++lineno;
        const char* p = line;
        while (*p == ' ' || *p == '\t') ++p;
        if (*p == '\n' || *p == '\0' || *p == '#') continue;
        Run run;
        if (!parse_line(p, run)) {
            std::fprintf(stderr, "%s: line %u: expected 'learner seed_state "
                         "world_seed_state nc steps path' (learner 0..3, seeds below 2**31, "
                         "nc 1..2**32-1): %s", argv[0], lineno, line);
            return 2;
        }
        all.push_back(run);
    }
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
            FILE* out = std::fopen(run.path.c_str(), "wb");
            if (!out) {
                std::fprintf(stderr, "%s: cannot write %s\n", argv[0], run.path.c_str());
                return 2;
            }
            std::fprintf(out, "{\"format\": \"rp-loop-trace\", \"version\": 1, "
                         "\"word_bits\": 32, \"record_words\": %d, \"layout\": %s, "
                         "\"learner\": %u, \"seed_state\": %" PRIu32 ", "
                         "\"world_seed_state\": %" PRIu32 ", \"nc\": %" PRIu32 ", "
                         "\"steps\": %" PRIu64 "}\n",
                         RECORD_WORDS, LAYOUT_JSON, run.learner, run.seed, run.world_seed,
                         run.nc, run.steps);
            std::fwrite(records[i].data(), sizeof(uint32_t), records[i].size(), out);
            if (std::fclose(out) != 0) {
                std::fprintf(stderr, "%s: cannot write %s\n", argv[0], run.path.c_str());
                return 2;
            }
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
