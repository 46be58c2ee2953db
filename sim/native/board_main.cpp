// The simulated board: the host link's Verilog (hdl.link.host_link.HostLink, module "board")
// under Verilator, its UART pins bridged to a pseudo-terminal, so that the host driver
// (python -m host, pyserial) talks to it as to a board's serial port.
//
// Usage: board_sim DIVISOR [IDLE_EXIT_S]
//   DIVISOR: clocks per UART bit, as the Verilog was built with.
//   IDLE_EXIT_S: exit after this many seconds with nothing from the host (default 60).
// It prints one line on standard output, {"pty": "/dev/pts/N"}, then runs: each byte the
// host writes to the pty goes to the board's rx pin as a UART frame, bit by bit at DIVISOR
// clocks a bit; the board's tx pin is sampled mid-bit by a receiver like the board's own
// and each byte goes to the pty. The clock runs on while anything is under way; when the
// line has been idle both ways for a while it waits for the host (poll) instead of
// clocking. It ends when its standard input closes (or after IDLE_EXIT_S with nothing
// from the host); the host may close the pty and open it again meanwhile, as a board's
// port. On exit, one line of JSON on standard error: clocks, bytes each way, framing
// errors seen on tx.

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include "verilated.h"
#include "Vboard.h"

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: board_sim DIVISOR [IDLE_EXIT_S]\n");
        return 2;
    }
    const int divisor = std::atoi(argv[1]);
    const double idle_exit = argc > 2 ? std::atof(argv[2]) : 60.0;
    if (divisor < 4) {
        std::fprintf(stderr, "board_sim: DIVISOR must be at least 4\n");
        return 2;
    }
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) || unlockpt(master)) {
        std::perror("board_sim: posix_openpt");
        return 1;
    }
    // raw mode on the slave side (no echo, no line editing, 8 bits)
    const char* name = ptsname(master);
    int slave = open(name, O_RDWR | O_NOCTTY);
    termios tio;
    tcgetattr(slave, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave, TCSANOW, &tio);
    close(slave);                      // the host opens it; its close ends the run (EIO)
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    std::printf("{\"pty\": \"%s\"}\n", name);
    std::fflush(stdout);

    Verilated::commandArgs(argc, argv);
    Vboard* top = new Vboard;
    top->clk = 0;
    top->rst = 1;
    top->rx = 1;
    for (int i = 0; i < 4; i++) {
        top->clk = 1; top->eval(); top->clk = 0; top->eval();
    }
    top->rst = 0;

    std::deque<uint8_t> to_board;      // bytes from the host, not yet on the rx pin
    // rx-pin transmitter
    int tx_bits_left = 0, tx_count = 0;
    uint16_t tx_shift = 0;
    // tx-pin receiver
    int rx_state = 0, rx_count = 0, rx_bit = 0;
    uint8_t rx_byte = 0, last_tx = 1;
    uint64_t clocks = 0, in_bytes = 0, out_bytes = 0, framing = 0, quiet = 0;
    std::string out;
    auto last_host = std::chrono::steady_clock::now();
    bool host_gone = false;

    while (!host_gone) {
        // from the host
        uint8_t buf[4096];
        ssize_t n = read(master, buf, sizeof buf);
        if (n > 0) {
            for (ssize_t i = 0; i < n; i++) to_board.push_back(buf[i]);
            in_bytes += n;
            last_host = std::chrono::steady_clock::now();
        } else if (n < 0 && errno == EIO) {
            // no host has the pty open (yet, or any more): the board keeps its state, as a
            // board does when its port is closed and opened again
        }
        // standard input closed: the run is over
        pollfd in{0, POLLIN, 0};
        if (poll(&in, 1, 0) > 0) {
            char c;
            if (read(0, &c, 1) <= 0) { host_gone = true; break; }
        }
        // run a batch of clocks
        for (int k = 0; k < 4096; k++) {
            if (tx_bits_left == 0 && !to_board.empty()) {
                tx_shift = (uint16_t)((1u << 9) | (to_board.front() << 1));
                to_board.pop_front();
                tx_bits_left = 10;
                tx_count = 0;
            }
            if (tx_bits_left) {
                top->rx = tx_shift & 1;
                if (++tx_count == divisor) {
                    tx_count = 0;
                    tx_shift >>= 1;
                    tx_bits_left--;
                }
            } else {
                top->rx = 1;
            }
            top->clk = 1; top->eval(); top->clk = 0; top->eval();
            clocks++;
            uint8_t line = top->tx;
            // the receiver: falling edge, confirm mid-bit, sample each bit's middle
            if (rx_state == 0) {
                if (last_tx && !line) { rx_state = 1; rx_count = divisor / 2; rx_bit = 0; }
            } else if (--rx_count == 0) {
                rx_count = divisor;
                if (rx_bit == 0) {
                    if (line) rx_state = 0; else rx_bit = 1;
                } else if (rx_bit <= 8) {
                    rx_byte = (uint8_t)((rx_byte >> 1) | (line << 7));
                    rx_bit++;
                } else {
                    if (line) { out.push_back((char)rx_byte); out_bytes++; }
                    else framing++;
                    rx_state = 0;
                }
            }
            last_tx = line;
            bool idle_now = tx_bits_left == 0 && to_board.empty() && rx_state == 0 && line;
            quiet = idle_now && !top->busy ? quiet + 1 : 0;
        }
        if (!out.empty()) {
            ssize_t w = write(master, out.data(), out.size());
            if (w > 0) out.erase(0, (size_t)w);
        }
        if (quiet > 100000 && out.empty()) {
            // nothing under way: wait for the host
            pollfd p{master, POLLIN, 0};
            poll(&p, 1, 20);
            if (p.revents & POLLHUP) usleep(5000);   // no host: poll does not wait
            double idle_s = std::chrono::duration<double>(
                std::chrono::steady_clock::now() - last_host).count();
            if (idle_s > idle_exit) break;
        }
    }
    std::fprintf(stderr, "{\"clocks\": %" PRIu64 ", \"bytes_in\": %" PRIu64
                 ", \"bytes_out\": %" PRIu64 ", \"tx_framing_errors\": %" PRIu64 "}\n",
                 clocks, in_bytes, out_bytes, framing);
    top->final();
    delete top;
    close(master);
    return 0;
}
