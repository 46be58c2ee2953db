// The native fast path's main: the Verilated closed loop (hdl.closed_loop.ClosedLoop built
// with nc=None, behind loop_top.v's input registers) run for whole runs with no Python per
// step, each run's trace records written to a file of its own.
//
// Usage: loop_sim [RUNS]     (RUNS: a file, or standard input when absent or "-")
//
// RUNS holds one run a line, six fields separated by blanks:
//     learner seed_state world_seed_state nc steps path
// learner is hdl.core.LEARNER_CODES' code (0 q, 1 ppc, 2 rp); the seeds are the LFSR
// registers (model.lfsr.seed_state, hdl.world.world_seed_state of the run's seed); nc >= 1;
// path is where the trace goes (no blanks, quotes or backslashes: it is echoed in JSON).
// Blank lines and lines starting with # are skipped.
//
// The trace file (sim/tracefile.py reads it; the layout is generated from
// hdl.closed_loop.loop_trace_layout into loop_layout.h at build time):
//   one line of JSON, ended by '\n': {"format": "rp-loop-trace", "version": 1,
//     "word_bits": 32, "record_words": W, "layout": [[name, offset, width, signed], ...],
//     "learner": .., "seed_state": .., "world_seed_state": .., "nc": .., "steps": ..}
//   then the records, W little-endian 32-bit words each: bit i of the trace payload is bit
//   i % 32 of word i / 32 (the layout's offsets count from bit 0 of word 0).
// A run that stops early (no record for TIMEOUT clocks) leaves fewer records than "steps".
//
// For each run one line of JSON on standard output:
//   {"path": .., "steps": records written, "clocks": clocks from the end of reset to the
//    last record's transfer, "sim_s": seconds (wall) in the simulation, "cpu_s": CPU seconds
//    of the process meanwhile, "status": "ok"|"stalled"}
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
#include "Vloop_top.h"
#include "loop_layout.h"   // LAYOUT_JSON, RECORD_WORDS, TRACE_VALID(top), copy_record

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the trace file's words are little-endian, written as the host holds them");

static const uint64_t TIMEOUT = 4096;       // clocks without a record: the loop stopped
static const size_t BUFFER_RECORDS = 8192;  // records per fwrite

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
    FILE* runs = stdin;
    if (argc > 2) {
        std::fprintf(stderr, "usage: %s [RUNS]\n", argv[0]);
        return 2;
    }
    if (argc == 2 && std::strcmp(argv[1], "-") != 0) {
        runs = std::fopen(argv[1], "r");
        if (!runs) {
            std::fprintf(stderr, "%s: cannot open %s\n", argv[0], argv[1]);
            return 2;
        }
    }
    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<Vloop_top>(context.get());
    int status = 0;
    char line[8192];
    unsigned lineno = 0;
    while (std::fgets(line, sizeof line, runs)) {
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
        FILE* out = std::fopen(run.path.c_str(), "wb");
        if (!out) {
            std::fprintf(stderr, "%s: cannot write %s\n", argv[0], run.path.c_str());
            return 2;
        }
        std::fprintf(out, "{\"format\": \"rp-loop-trace\", \"version\": 1, \"word_bits\": 32, "
                     "\"record_words\": %d, \"layout\": %s, \"learner\": %u, "
                     "\"seed_state\": %" PRIu32 ", \"world_seed_state\": %" PRIu32 ", "
                     "\"nc\": %" PRIu32 ", \"steps\": %" PRIu64 "}\n",
                     RECORD_WORDS, LAYOUT_JSON, run.learner, run.seed, run.world_seed,
                     run.nc, run.steps);
        uint64_t clocks;
        double seconds, cpu;
        uint64_t n = simulate(top.get(), run, out, clocks, seconds, cpu);
        if (std::fclose(out) != 0) {
            std::fprintf(stderr, "%s: cannot write %s\n", argv[0], run.path.c_str());
            return 2;
        }
        bool ok = n == run.steps;
        if (!ok) status = 1;
        std::printf("{\"path\": \"%s\", \"steps\": %" PRIu64 ", \"clocks\": %" PRIu64
                    ", \"sim_s\": %.6f, \"cpu_s\": %.6f, \"status\": \"%s\"}\n",
                    run.path.c_str(), n, clocks, seconds, cpu, ok ? "ok" : "stalled");
        std::fflush(stdout);
    }
    top->final();
    return status;
}
