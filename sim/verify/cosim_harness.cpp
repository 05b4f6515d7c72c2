// Streams input vectors through a Verilated unit, one per clock, and writes its outputs.
//
// The design is compiled with `--prefix Vdut`. Its ports come from the header cosim_ports.h,
// which fxshade.sim.verify.cosim writes from the Verilog sidecar into the build folder:
//
//   PORT_CLK PORT_RST PORT_IN_VALID PORT_IN_READY PORT_OUT_VALID PORT_OUT_READY
//                           names of the clock, reset and handshake ports
//   INPUT_COUNT             fields of the input payload (at least 1)
//   OUTPUT_COUNT            fields of the output payload (at least 1)
//   INPUT_FIELDS(X)         X(INDEX, PORT, BITS) for each input field, in field order
//   OUTPUT_FIELDS(X)        X(INDEX, PORT, BITS) for each output field, in field order
//   OUT_BYTES               1, 2, 4 or 8: bytes of each output code written (the widest
//                           output field fits)
//
// Every field is 1 to 64 bits wide. Input codes are int64 (a signed field's negative codes
// included) and are masked to the port's width; output codes are written unsigned, zero
// extended to OUT_BYTES: sign extension of signed fields is the reader's business.
//
// Usage:
//   cosim grid LO COUNT ROWS ROWS_FILE OUT [options]
//       for each of ROWS rows of ROWS_FILE (INPUT_COUNT - 1 int64 codes each, native order:
//       the fields after the first), every code LO .. LO + COUNT - 1 of the first field (the
//       inner loop); ROWS_FILE is not read, and may be "-", when INPUT_COUNT is 1
//   cosim file COUNT BLOCK IN OUT [options]
//       COUNT vectors from IN, a path or "-" for stdin, in blocks of BLOCK vectors (the last
//       block holds the rest): a block is the int64 codes (native order) of its vectors'
//       first field, then those of the second field, and so on. The harness reads a block at
//       a time as the simulation goes.
//   OUT is a path or "-" for stdout; each vector's OUTPUT_COUNT codes are written together
//   (row-major), in input order.
//   options: backpressure=P gaps=G seed=S latency=L  (P, G: per-cycle probabilities in [0, 1))
//
// The harness also checks the stream protocol: while out_valid is high and out_ready low,
// out_valid and every output field must hold; no output may appear without an input in
// flight; every input must come out; each sample's latency (output cycle minus input transfer
// cycle) must be at least L, and exactly L when there is no backpressure. On stderr it prints
// one line "stats cycles=... vectors=... latency_min=... latency_max=..." and, on a violation,
// a line starting with "protocol:"; a violation exits with status 3, bad usage (or inputs that
// end early) with status 2, a failed write with status 4.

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

#include "cosim_ports.h"

#if !defined(INPUT_COUNT) || !defined(OUTPUT_COUNT) || INPUT_COUNT < 1 || OUTPUT_COUNT < 1
#error "cosim_ports.h must define INPUT_COUNT >= 1 and OUTPUT_COUNT >= 1"
#endif

#if OUT_BYTES == 1
typedef uint8_t out_word;
#elif OUT_BYTES == 2
typedef uint16_t out_word;
#elif OUT_BYTES == 4
typedef uint32_t out_word;
#elif OUT_BYTES == 8
typedef uint64_t out_word;
#else
#error "OUT_BYTES must be 1, 2, 4 or 8"
#endif

// The low BITS bits (1 to 64) of a word.
#define FIELD_MASK(bits) (~0ull >> (64 - (bits)))

// Vdut::eval() wraps the design's evaluation in bookkeeping for dynamic objects and
// multithreaded messages, two mutex round trips per call: more than half of the time of a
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
// Output codes buffered before a write: whole vectors.
const size_t OUT_BUFFER = (size_t)OUTPUT_COUNT * ((1 << 16) / OUTPUT_COUNT + 1);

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

uint64_t count_of(const char *text, const char *name) {
    char *end;
    errno = 0;
    unsigned long long value = strtoull(text, &end, 10);
    if (!*text || *end || errno || text[0] == '-') {
        fprintf(stderr, "usage: %s must be a count >= 0, not %s\n", name, text);
        exit(2);
    }
    return (uint64_t)value;
}

FILE *open_input(const char *path) {
    if (strcmp(path, "-") == 0) return stdin;
    FILE *file = fopen(path, "rb");
    if (!file) {
        fprintf(stderr, "usage: cannot open %s: %s\n", path, strerror(errno));
        exit(2);
    }
    return file;
}

// Exactly `count` int64 codes from `file` into `data`; exits if the file ends before.
void read_codes(FILE *file, const char *path, int64_t *data, uint64_t count) {
    if (count && fread(data, sizeof(int64_t), count, file) != count) {
        fprintf(stderr, "usage: %s ended before the %" PRIu64 " int64 codes expected\n", path,
                count);
        exit(2);
    }
}

// The input vectors: generated on the fly (grid) or read in blocks (file).
struct Source {
    bool grid = false;
    uint64_t count = 0;   // vectors in all
    uint64_t index = 0;   // vectors transferred so far
    // Grid: the first field runs over lo .. lo + inner_count - 1 for each row of `rows`.
    int64_t lo = 0;
    uint64_t inner_count = 0;
    std::vector<int64_t> rows;
    uint64_t inner = 0;                  // position in the row, kept incrementally
    const int64_t *row = nullptr;        // the current row's other fields
    // File: blocks of block_size vectors, field by field.
    FILE *file = nullptr;
    const char *path = nullptr;
    uint64_t block_size = 0;
    std::vector<int64_t> block;
    uint64_t block_rows = 0, block_pos = 0;

    bool done() const { return index == count; }

    // Drive the input ports with the current vector.
    void load(Vdut *top) {
        if (grid) {
            const int64_t first = lo + (int64_t)inner;
            const int64_t *other = row;
#define COSIM_SET_GRID(i, port, bits) \
            top->port = (uint64_t)((i) == 0 ? first : other[(i) == 0 ? 0 : (i) - 1]) \
                        & FIELD_MASK(bits);
            INPUT_FIELDS(COSIM_SET_GRID)
#undef COSIM_SET_GRID
            (void)other;
        } else {
            if (block_pos == block_rows) {
                block_rows = count - index < block_size ? count - index : block_size;
                read_codes(file, path, block.data(), block_rows * INPUT_COUNT);
                block_pos = 0;
            }
            const int64_t *codes = block.data() + block_pos;
            const uint64_t stride = block_rows;
#define COSIM_SET_FILE(i, port, bits) \
            top->port = (uint64_t)codes[(i) * stride] & FIELD_MASK(bits);
            INPUT_FIELDS(COSIM_SET_FILE)
#undef COSIM_SET_FILE
        }
    }

    void advance() {
        ++index;
        if (grid) {
            if (++inner == inner_count) {
                inner = 0;
                row += INPUT_COUNT - 1;
            }
        } else {
            ++block_pos;
        }
    }
};

const char *const OUTPUT_NAMES[OUTPUT_COUNT] = {
#define COSIM_NAME(i, port, bits) #port,
    OUTPUT_FIELDS(COSIM_NAME)
#undef COSIM_NAME
};

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2) usage("cosim grid|file ... (see cosim_harness.cpp)");
    std::string mode = argv[1];
    Source source;
    int first_option;
    const char *out_path;
    if (mode == "grid") {
        if (argc < 7) usage("cosim grid LO COUNT ROWS ROWS_FILE OUT [options]");
        source.grid = true;
        char *end;
        source.lo = strtoll(argv[2], &end, 10);
        if (!*argv[2] || *end) usage("LO must be an integer code");
        source.inner_count = count_of(argv[3], "COUNT");
        const uint64_t rows = count_of(argv[4], "ROWS");
        if (source.inner_count && rows > UINT64_MAX / source.inner_count)
            usage("COUNT * ROWS must fit 64 bits");
        source.rows.resize(rows * (INPUT_COUNT - 1) + 1);
        if (INPUT_COUNT > 1) {
            FILE *file = open_input(argv[5]);
            read_codes(file, argv[5], source.rows.data(), rows * (INPUT_COUNT - 1));
            if (file != stdin) fclose(file);
        }
        source.row = source.rows.data();
        source.count = source.inner_count * rows;
        out_path = argv[6];
        first_option = 7;
    } else if (mode == "file") {
        if (argc < 6) usage("cosim file COUNT BLOCK IN OUT [options]");
        source.count = count_of(argv[2], "COUNT");
        source.block_size = count_of(argv[3], "BLOCK");
        if (source.block_size == 0 || source.block_size > (1ull << 32) / INPUT_COUNT)
            usage("BLOCK must lie in [1, 2**32 / INPUT_COUNT]");
        source.path = argv[4];
        source.file = open_input(argv[4]);
        const uint64_t first_block = source.count < source.block_size ? source.count
                                                                      : source.block_size;
        source.block.resize(first_block * INPUT_COUNT + 1);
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
        else if (name == "seed") random.state = count_of(value, "seed");
        else if (name == "latency") latency = count_of(value, "latency");
        else usage("options are backpressure=P gaps=G seed=S latency=L");
    }

    FILE *out = strcmp(out_path, "-") == 0 ? stdout : fopen(out_path, "wb");
    if (!out) {
        fprintf(stderr, "usage: cannot open %s: %s\n", out_path, strerror(errno));
        return 2;
    }
    std::vector<out_word> buffer(OUT_BUFFER);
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
    out_word now[OUTPUT_COUNT];
    out_word held_out[OUTPUT_COUNT] = {};
    // A generous bound for the drain: the pipeline must empty within this many cycles.
    const uint64_t drain_limit = 1000 + 1000 * latency;
    uint64_t drain_cycles = 0;

    while (out_count < source.count) {
        if (!pending && !source.done() && !(random_gaps && random.below(gap_threshold))) {
            source.load(top.get());
            pending = true;
        }
        const bool ready = !(random_ready && random.below(stall_threshold));
        top->PORT_IN_VALID = pending;
        top->PORT_OUT_READY = ready;
        top->PORT_CLK = 0;
        evaluate(top.get());

        const bool out_valid = top->PORT_OUT_VALID;
#define COSIM_READ(i, port, bits) now[i] = (out_word)top->port;
        OUTPUT_FIELDS(COSIM_READ)
#undef COSIM_READ
        // One branch, on the violation itself: `held` is as random as the stalls, and whether
        // an output changes is as random as the data.
        uint64_t changed = 0;
        for (int i = 0; i < OUTPUT_COUNT; ++i) changed |= (uint64_t)(now[i] ^ held_out[i]);
        const unsigned violation =
            (unsigned)held & ((unsigned)!out_valid | (unsigned)(changed != 0));
        if (__builtin_expect(violation, 0)) {
            if (!out_valid)
                protocol("out_valid fell while out_ready was low, at cycle "
                         + std::to_string(cycle));
            for (int i = 0; i < OUTPUT_COUNT; ++i)
                if (now[i] != held_out[i])
                    protocol(std::string(OUTPUT_NAMES[i]) + " changed while out_ready was "
                             "low, at cycle " + std::to_string(cycle));
        }
        if (out_valid && ready) {
            if (out_count == in_count)
                protocol("an output without an input in flight, at cycle "
                         + std::to_string(cycle));
            uint64_t sample_latency = cycle - in_cycle[out_count & (RING - 1)];
            if (sample_latency < latency_min) latency_min = sample_latency;
            if (sample_latency > latency_max) latency_max = sample_latency;
            for (int i = 0; i < OUTPUT_COUNT; ++i) buffer[buffered++] = now[i];
            if (buffered == OUT_BUFFER) {
                if (fwrite(buffer.data(), sizeof(out_word), buffered, out) != buffered) {
                    fprintf(stderr, "output: write failed: %s\n", strerror(errno));
                    return 4;
                }
                buffered = 0;
            }
            ++out_count;
        }
        held = out_valid && !ready;
        for (int i = 0; i < OUTPUT_COUNT; ++i) held_out[i] = now[i];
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
    if (buffered && fwrite(buffer.data(), sizeof(out_word), buffered, out) != buffered) {
        fprintf(stderr, "output: write failed: %s\n", strerror(errno));
        return 4;
    }
    if (fflush(out) != 0) {
        fprintf(stderr, "output: write failed: %s\n", strerror(errno));
        return 4;
    }
    if (out != stdout) fclose(out);
    if (source.file && source.file != stdin) fclose(source.file);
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
