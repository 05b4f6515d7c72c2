// Streams input vectors through a Verilated lobe unit, one per clock, and writes its outputs.
//
// The design is compiled with `--prefix Vdut`; its port names come from macros that
// fxshade.sim.verify.cosim defines from the Verilog sidecar:
//
//   PORT_CLK PORT_RST PORT_IN_VALID PORT_IN_READY PORT_IN_COS PORT_IN_N PORT_OUT_VALID
//   PORT_OUT_READY PORT_OUT_Y      port names (PORT_IN_N absent when n is a constant)
//   COS_BITS                       width of the signed cos port
//   Y_BYTES                        4 or 8: bytes of each output code written
//
// Usage:
//   cosim grid COS_LO COS_COUNT N_FILE OUT [options]
//       every cos code COS_LO .. COS_LO + COS_COUNT - 1 (the inner loop) for every n code
//       listed in N_FILE (int64, native order; ignored and may be "-" when n is constant)
//   cosim file COS_FILE N_FILE COUNT OUT [options]
//       COUNT vectors from two int64 files (N_FILE ignored when n is constant)
//   OUT is a path or "-" for stdout; outputs are unsigned Y_BYTES-byte codes in input order.
//   options: backpressure=P gaps=G seed=S latency=L  (P, G: per-cycle probabilities in [0, 1))
//
// The harness also checks the stream protocol: while out_valid is high and out_ready low,
// out_valid and out_y must hold; no output may appear without an input in flight; every
// input must come out; each sample's latency (output cycle minus input transfer cycle) must
// be at least L, and exactly L when there is no backpressure. On stderr it prints one line
// "stats cycles=... vectors=... latency_min=... latency_max=..." and, on a violation, a line
// starting with "protocol:"; a violation exits with status 3, bad usage with status 2.

#include <cerrno>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "Vdut.h"
#include "verilated.h"

#if Y_BYTES == 4
typedef uint32_t y_word;
#elif Y_BYTES == 8
typedef uint64_t y_word;
#else
#error "Y_BYTES must be 4 or 8"
#endif

// Vdut::eval() wraps the design's evaluation in bookkeeping for dynamic objects and
// multithreaded messages, two mutex round trips per call: more than half of the time of this
// small design. The design has neither, so after a first eval() for initialization the harness
// calls the evaluation itself. Define COSIM_PUBLIC_EVAL to use eval() throughout.
void Vdut___024root___eval(Vdut___024root *root);

namespace {

#ifdef COSIM_PUBLIC_EVAL
inline void evaluate(Vdut *top) { top->eval(); }
#else
inline void evaluate(Vdut *top) { Vdut___024root___eval(top->rootp); }
#endif

// Large enough for every sample in flight: a pipeline holds about one per register stage.
const uint64_t RING = 1 << 12;
const size_t OUT_BUFFER = 1 << 16;
const uint64_t COS_MASK = COS_BITS >= 64 ? ~0ull : ((1ull << COS_BITS) - 1);

[[noreturn]] void usage(const char *message) {
    fprintf(stderr, "usage: %s\n", message);
    exit(2);
}

[[noreturn]] void protocol(const std::string &message) {
    fprintf(stderr, "protocol: %s\n", message.c_str());
    fflush(stderr);
    exit(3);
}

// splitmix64: small, fast and good enough for stall patterns.
struct Random {
    uint64_t state;
    uint64_t next() {
        uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    // True with probability `threshold / 2**32`.
    bool below(uint64_t threshold) { return (next() >> 32) < threshold; }
};

uint64_t threshold_of(const char *text, const char *name) {
    char *end;
    double p = strtod(text, &end);
    if (*end || !(p >= 0.0 && p < 1.0)) {
        fprintf(stderr, "usage: %s must lie in [0, 1), not %s\n", name, text);
        exit(2);
    }
    return (uint64_t)(p * 4294967296.0);
}

std::vector<int64_t> read_int64(const char *path, uint64_t count) {
    std::vector<int64_t> data(count);
    FILE *file = fopen(path, "rb");
    if (!file) {
        fprintf(stderr, "usage: cannot open %s: %s\n", path, strerror(errno));
        exit(2);
    }
    if (count && fread(data.data(), sizeof(int64_t), count, file) != count) {
        fprintf(stderr, "usage: %s holds fewer than %" PRIu64 " int64 codes\n", path, count);
        exit(2);
    }
    fclose(file);
    return data;
}

uint64_t file_codes(const char *path) {
    FILE *file = fopen(path, "rb");
    if (!file) {
        fprintf(stderr, "usage: cannot open %s: %s\n", path, strerror(errno));
        exit(2);
    }
    fseek(file, 0, SEEK_END);
    long bytes = ftell(file);
    fclose(file);
    return (uint64_t)bytes / sizeof(int64_t);
}

// The input vectors, generated on the fly (grid) or read from files.
struct Source {
    bool grid = false;
    int64_t cos_lo = 0;
    uint64_t cos_count = 0;
    std::vector<int64_t> cos, n;
    uint64_t count = 0;
    uint64_t index = 0;
    // Grid position, kept incrementally: no division per vector.
    uint64_t cos_index = 0, n_index = 0;

    bool done() const { return index == count; }
    int64_t cos_code() const { return grid ? cos_lo + (int64_t)cos_index : cos[index]; }
    int64_t n_code() const {
        if (grid) return n.empty() ? 0 : n[n_index];
        return n.empty() ? 0 : n[index];
    }
    void advance() {
        ++index;
        if (grid && ++cos_index == cos_count) {
            cos_index = 0;
            ++n_index;
        }
    }
};

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2) usage("cosim grid|file ... (see cosim_harness.cpp)");
    std::string mode = argv[1];
    Source source;
    int first_option;
    const char *out_path;
#ifdef PORT_IN_N
    const bool has_n = true;
#else
    const bool has_n = false;
#endif
    if (mode == "grid") {
        if (argc < 6) usage("cosim grid COS_LO COS_COUNT N_FILE OUT [options]");
        source.grid = true;
        source.cos_lo = strtoll(argv[2], nullptr, 10);
        source.cos_count = strtoull(argv[3], nullptr, 10);
        uint64_t rows = 1;
        if (has_n) {
            rows = file_codes(argv[4]);
            source.n = read_int64(argv[4], rows);
        }
        source.count = source.cos_count * rows;
        out_path = argv[5];
        first_option = 6;
    } else if (mode == "file") {
        if (argc < 6) usage("cosim file COS_FILE N_FILE COUNT OUT [options]");
        source.count = strtoull(argv[4], nullptr, 10);
        source.cos = read_int64(argv[2], source.count);
        if (has_n) source.n = read_int64(argv[3], source.count);
        out_path = argv[5];
        first_option = 6;
    } else {
        usage("the first argument must be grid or file");
    }
    uint64_t stall_threshold = 0, gap_threshold = 0, latency = 0;
    Random random{1};
    for (int i = first_option; i < argc; ++i) {
        std::string option = argv[i];
        size_t eq = option.find('=');
        if (eq == std::string::npos) usage("options are NAME=VALUE");
        std::string name = option.substr(0, eq);
        const char *value = argv[i] + eq + 1;
        if (name == "backpressure") stall_threshold = threshold_of(value, "backpressure");
        else if (name == "gaps") gap_threshold = threshold_of(value, "gaps");
        else if (name == "seed") random.state = strtoull(value, nullptr, 10);
        else if (name == "latency") latency = strtoull(value, nullptr, 10);
        else usage("options are backpressure=P gaps=G seed=S latency=L");
    }

    FILE *out = strcmp(out_path, "-") == 0 ? stdout : fopen(out_path, "wb");
    if (!out) {
        fprintf(stderr, "usage: cannot open %s: %s\n", out_path, strerror(errno));
        return 2;
    }
    std::vector<y_word> buffer(OUT_BUFFER);
    size_t buffered = 0;

    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<Vdut>(context.get());
    top->PORT_IN_VALID = 0;
    top->PORT_OUT_READY = 0;
    top->PORT_RST = 1;
    top->PORT_CLK = 0;
    top->eval();
    for (int i = 0; i < 2; ++i) {
        top->PORT_CLK = 1;
        evaluate(top.get());
        top->PORT_CLK = 0;
        evaluate(top.get());
    }
    top->PORT_RST = 0;

    std::vector<uint64_t> in_cycle(RING);
    uint64_t in_count = 0, out_count = 0, cycle = 0;
    uint64_t latency_min = UINT64_MAX, latency_max = 0;
    const bool random_ready = stall_threshold != 0, random_gaps = gap_threshold != 0;
    bool pending = false;
    bool held = false;      // out_valid was high and out_ready low in the previous cycle
    y_word held_y = 0;
    // A generous bound for the drain: the pipeline must empty within this many cycles.
    const uint64_t drain_limit = 1000 + 1000 * latency;
    uint64_t drain_cycles = 0;

    while (out_count < source.count) {
        if (!pending && !source.done() && !(random_gaps && random.below(gap_threshold))) {
            top->PORT_IN_COS = (uint64_t)source.cos_code() & COS_MASK;
#ifdef PORT_IN_N
            top->PORT_IN_N = (uint64_t)source.n_code();
#endif
            pending = true;
        }
        const bool ready = !(random_ready && random.below(stall_threshold));
        top->PORT_IN_VALID = pending;
        top->PORT_OUT_READY = ready;
        top->PORT_CLK = 0;
        evaluate(top.get());

        const bool out_valid = top->PORT_OUT_VALID;
        const y_word y = (y_word)top->PORT_OUT_Y;
        if (held && (!out_valid || y != held_y))
            protocol("out_valid or out_y changed while out_ready was low, at cycle "
                     + std::to_string(cycle));
        if (out_valid && ready) {
            if (out_count == in_count)
                protocol("an output without an input in flight, at cycle "
                         + std::to_string(cycle));
            uint64_t sample_latency = cycle - in_cycle[out_count & (RING - 1)];
            if (sample_latency < latency_min) latency_min = sample_latency;
            if (sample_latency > latency_max) latency_max = sample_latency;
            buffer[buffered++] = y;
            if (buffered == OUT_BUFFER) {
                if (fwrite(buffer.data(), sizeof(y_word), buffered, out) != buffered) {
                    fprintf(stderr, "output: write failed: %s\n", strerror(errno));
                    return 4;
                }
                buffered = 0;
            }
            ++out_count;
        }
        held = out_valid && !ready;
        held_y = y;
        if (pending && top->PORT_IN_READY) {
            if (in_count - out_count >= RING) protocol("more samples in flight than the harness "
                                                       "tracks");
            in_cycle[in_count & (RING - 1)] = cycle;
            ++in_count;
            source.advance();
            pending = false;
        }
        top->PORT_CLK = 1;
        evaluate(top.get());
        ++cycle;
        if (source.done() && !pending && ++drain_cycles > drain_limit)
            protocol(std::to_string(source.count - out_count) + " of "
                     + std::to_string(source.count) + " samples never came out");
    }
    if (buffered && fwrite(buffer.data(), sizeof(y_word), buffered, out) != buffered) {
        fprintf(stderr, "output: write failed: %s\n", strerror(errno));
        return 4;
    }
    if (fflush(out) != 0) {
        fprintf(stderr, "output: write failed: %s\n", strerror(errno));
        return 4;
    }
    if (out != stdout) fclose(out);
    top->final();
    if (source.count == 0) latency_min = latency_max = latency;
    fprintf(stderr, "stats cycles=%" PRIu64 " vectors=%" PRIu64 " latency_min=%" PRIu64
            " latency_max=%" PRIu64 "\n", cycle, out_count, latency_min, latency_max);
    if (latency_min < latency)
        protocol("a sample came out after " + std::to_string(latency_min)
                 + " cycles; the declared latency is " + std::to_string(latency));
    if (!random_ready && latency_max != latency)
        protocol("without backpressure a sample took " + std::to_string(latency_max)
                 + " cycles; the declared latency is " + std::to_string(latency));
    return 0;
}
