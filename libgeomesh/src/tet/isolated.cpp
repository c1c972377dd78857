// run_isolated: a job in a forked child process, so that an abort() inside a third-party
// library (TetGen's assertions) or a runaway run cannot take the tool down with it.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <thread>

#include "geomesh/core/error.h"
#include "geomesh/tet.h"

namespace geomesh {

namespace {

std::string slurp(std::FILE* f) {
    std::string s;
    if (std::fflush(f) != 0 || std::fseek(f, 0, SEEK_END) != 0) {
        return s;
    }
    const long n = std::ftell(f);
    if (n <= 0 || std::fseek(f, 0, SEEK_SET) != 0) {
        return s;
    }
    s.resize(static_cast<std::size_t>(n));
    const std::size_t got = std::fread(s.data(), 1, s.size(), f);
    s.resize(got);
    return s;
}

struct FileCloser {
    void operator()(std::FILE* f) const {
        if (f) std::fclose(f);
    }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

std::string IsolatedRun::describe() const {
    if (ok) return "finished";
    if (timed_out) return "stopped after the time limit";
    if (signal != 0) {
        std::string name = std::to_string(signal);
        if (signal == SIGABRT) name = "SIGABRT (an internal assertion or abort)";
        if (signal == SIGSEGV) name = "SIGSEGV (an invalid memory access)";
        if (signal == SIGKILL) name = "SIGKILL (out of memory or killed)";
        if (signal == SIGFPE) name = "SIGFPE (an arithmetic fault)";
        return "killed by " + name;
    }
    return "exited with status " + std::to_string(exit_code);
}

IsolatedRun run_isolated(const std::function<int(std::FILE*)>& job, double timeout_s) {
    File data(std::tmpfile());
    File log(std::tmpfile());
    if (!data || !log) {
        throw IoError(std::string("cannot create a temporary file: ") + std::strerror(errno));
    }
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    if (pid < 0) {
        throw AlgorithmFailure(std::string("cannot start the engine process: ") +
                               std::strerror(errno));
    }
    if (pid == 0) {
        // Child: what the job prints goes to the log; the result to the data file.
        dup2(fileno(log.get()), STDOUT_FILENO);
        dup2(fileno(log.get()), STDERR_FILENO);
        int rc = 0;
        try {
            rc = job(data.get());
        } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            rc = 100;
        } catch (int code) {  // TetGen's terminatetetgen() in library mode
            std::fprintf(stderr, "engine error code %d\n", code);
            rc = code > 0 && code < 100 ? code : 100;
        } catch (...) {
            std::fprintf(stderr, "unknown exception\n");
            rc = 100;
        }
        std::fflush(data.get());
        std::fflush(stdout);
        std::fflush(stderr);
        _exit(rc);
    }
    IsolatedRun run;
    const auto start = std::chrono::steady_clock::now();
    int status = 0;
    auto pause = std::chrono::microseconds(200);
    for (;;) {
        const pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid) {
            break;
        }
        if (w < 0 && errno != EINTR) {
            throw AlgorithmFailure(std::string("lost the engine process: ") + std::strerror(errno));
        }
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (timeout_s > 0.0 && elapsed > timeout_s) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            run.timed_out = true;
            break;
        }
        std::this_thread::sleep_for(pause);
        pause = std::min(pause * 2, std::chrono::microseconds(20000));
    }
    run.log = slurp(log.get());
    if (run.timed_out) {
        return run;
    }
    if (WIFSIGNALED(status)) {
        run.signal = WTERMSIG(status);
    } else if (WIFEXITED(status)) {
        run.exit_code = WEXITSTATUS(status);
        run.ok = run.exit_code == 0;
    }
    if (run.ok) {
        run.data = slurp(data.get());
    }
    return run;
}

}  // namespace geomesh
