// run_isolated: a job in a forked child process, so that an abort() inside a third-party
// library (TetGen's assertions) or a runaway run cannot take the tool down with it.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <thread>
#include <vector>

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

std::vector<IsolatedRun> run_isolated_all(const std::vector<std::function<int(std::FILE*)>>& jobs,
                                          double timeout_s,
                                          std::size_t at_once) {
    struct Child {
        pid_t pid = -1;
        File data, log;
    };
    std::vector<IsolatedRun> runs(jobs.size());
    std::vector<Child> children(jobs.size());
    at_once = std::max<std::size_t>(at_once, 1);
    std::size_t next = 0, running = 0, done = 0;
    auto start = [&](std::size_t i) {
        Child& c = children[i];
        c.data.reset(std::tmpfile());
        c.log.reset(std::tmpfile());
        if (!c.data || !c.log) {
            throw IoError(std::string("cannot create a temporary file: ") + std::strerror(errno));
        }
        std::fflush(stdout);
        std::fflush(stderr);
        c.pid = fork();
        if (c.pid < 0) {
            throw AlgorithmFailure(std::string("cannot start the engine process: ") +
                                   std::strerror(errno));
        }
        if (c.pid == 0) {
            // Child: what the job prints goes to the log; the result to the data file.
            dup2(fileno(c.log.get()), STDOUT_FILENO);
            dup2(fileno(c.log.get()), STDERR_FILENO);
            int rc = 0;
            try {
                rc = jobs[i](c.data.get());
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
            std::fflush(c.data.get());
            std::fflush(stdout);
            std::fflush(stderr);
            _exit(rc);
        }
        ++running;
    };
    auto finish = [&](std::size_t i, int status, bool timed_out) {
        Child& c = children[i];
        IsolatedRun& run = runs[i];
        run.timed_out = timed_out;
        run.log = slurp(c.log.get());
        if (!timed_out) {
            if (WIFSIGNALED(status)) {
                run.signal = WTERMSIG(status);
            } else if (WIFEXITED(status)) {
                run.exit_code = WEXITSTATUS(status);
                run.ok = run.exit_code == 0;
            }
            if (run.ok) run.data = slurp(c.data.get());
        }
        c.pid = -1;
        c.data.reset();
        c.log.reset();
        --running;
        ++done;
    };
    // Every child is forked from this thread, which starts no other: a child never inherits a
    // lock another thread of this process held (an allocator's, under a sanitizer, say).
    const auto begin = std::chrono::steady_clock::now();
    auto over = [&] {
        return timeout_s > 0.0 &&
               std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count() >
                   timeout_s;
    };
    auto pause = std::chrono::microseconds(200);
    while (done < jobs.size()) {
        while (running < at_once && next < jobs.size()) {
            if (over()) {  // no time left for the jobs not started
                for (; next < jobs.size(); ++next) {
                    runs[next].timed_out = true;
                    ++done;
                }
                break;
            }
            start(next++);
            pause = std::chrono::microseconds(200);
        }
        bool ended = false;
        for (std::size_t i = 0; i < jobs.size(); ++i) {
            Child& c = children[i];
            if (c.pid <= 0) continue;
            int status = 0;
            const pid_t w = waitpid(c.pid, &status, WNOHANG);
            if (w == c.pid) {
                finish(i, status, false);
                ended = true;
                continue;
            }
            if (w < 0 && errno != EINTR) {
                throw AlgorithmFailure(std::string("lost the engine process: ") +
                                       std::strerror(errno));
            }
            if (over()) {
                kill(c.pid, SIGKILL);
                waitpid(c.pid, &status, 0);
                finish(i, status, true);
                ended = true;
            }
        }
        if (!ended && done < jobs.size()) {
            std::this_thread::sleep_for(pause);
            pause = std::min(pause * 2, std::chrono::microseconds(20000));
        }
    }
    return runs;
}

IsolatedRun run_isolated(const std::function<int(std::FILE*)>& job, double timeout_s) {
    return std::move(run_isolated_all({job}, timeout_s, 1).front());
}

}  // namespace geomesh
