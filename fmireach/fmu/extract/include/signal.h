typedef int sig_atomic_t;
