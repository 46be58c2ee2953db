// The run lines and the trace files of the fast path's mains (loop_main.cpp, multi_main.cpp):
// the runs' file opened, a run line read and checked, a run's trace file opened with its
// header line and closed.
//
// RUNS holds one run a line, six fields separated by blanks:
//     learner seed_state world_seed_state nc steps path
// learner is hdl.core.learner_core.LEARNER_CODES' code (0 q, 1 ppc, 2 rp); the seeds are the LFSR
// registers (model.lfsr.seed_state, hdl.world.reference.world_seed_state of the run's
// seed); nc >= 1; path is where the trace goes (no blanks, quotes or backslashes: it is
// echoed in JSON). Blank lines and lines starting with # are skipped.
//
// The trace file (sim/tracefile.py reads it; the layout is generated from
// hdl.world.closed_loop.loop_trace_layout into loop_layout.h at build time):
//   one line of JSON, ended by '\n': {"format": "rp-loop-trace", "version": 1,
//     "word_bits": 32, "record_words": W, "layout": [[name, offset, width, signed], ...],
//     "learner": .., "seed_state": .., "world_seed_state": .., "nc": .., "steps": ..}
//   then the records, W little-endian 32-bit words each: bit i of the trace payload is bit
//   i % 32 of word i / 32 (the layout's offsets count from bit 0 of word 0).
// The mains write the records; a run that stops early leaves fewer than "steps".

#pragma once

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>

#include "loop_layout.h"   // LAYOUT_JSON, RECORD_WORDS

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the trace file's words are little-endian, written as the host holds them");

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

// The runs' file of "main [RUNS]": RUNS, or standard input when absent or "-"; nullptr
// (with a message on stderr) on bad usage or a file that cannot be opened.
static FILE* open_runs(int argc, char** argv) {
    if (argc > 2) {
        std::fprintf(stderr, "usage: %s [RUNS]\n", argv[0]);
        return nullptr;
    }
    if (argc == 2 && std::strcmp(argv[1], "-") != 0) {
        FILE* in = std::fopen(argv[1], "r");
        if (!in) std::fprintf(stderr, "%s: cannot open %s\n", argv[0], argv[1]);
        return in;
    }
    return stdin;
}

// The next run of `in`, lineno counting its lines: 1, or 0 at its end, or -1 on a bad
// line (with a message on stderr, prog first).
static int next_run(FILE* in, const char* prog, unsigned& lineno, Run& run) {
    char line[8192];
    while (std::fgets(line, sizeof line, in)) {
        ++lineno;
        const char* p = line;
        while (*p == ' ' || *p == '\t') ++p;
        if (*p == '\n' || *p == '\0' || *p == '#') continue;
        if (parse_line(p, run)) return 1;
        std::fprintf(stderr, "%s: line %u: expected 'learner seed_state "
                     "world_seed_state nc steps path' (learner 0..3, seeds below 2**31, "
                     "nc 1..2**32-1): %s", prog, lineno, line);
        return -1;
    }
    return 0;
}

static double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// The run's trace file, its header line written; nullptr (with a message on stderr) if it
// cannot be opened.
static FILE* open_trace(const char* prog, const Run& run) {
    FILE* out = std::fopen(run.path.c_str(), "wb");
    if (!out) {
        std::fprintf(stderr, "%s: cannot write %s\n", prog, run.path.c_str());
        return nullptr;
    }
    std::fprintf(out, "{\"format\": \"rp-loop-trace\", \"version\": 1, \"word_bits\": 32, "
                 "\"record_words\": %d, \"layout\": %s, \"learner\": %u, "
                 "\"seed_state\": %" PRIu32 ", \"world_seed_state\": %" PRIu32 ", "
                 "\"nc\": %" PRIu32 ", \"steps\": %" PRIu64 "}\n",
                 RECORD_WORDS, LAYOUT_JSON, run.learner, run.seed, run.world_seed,
                 run.nc, run.steps);
    return out;
}

// Closes a trace file of open_trace; false (with a message on stderr) if writing failed.
static bool close_trace(const char* prog, FILE* out, const Run& run) {
    if (std::fclose(out) == 0) return true;
    std::fprintf(stderr, "%s: cannot write %s\n", prog, run.path.c_str());
    return false;
}
