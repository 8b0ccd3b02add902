/* fem/pool.c — a fork-join team of POSIX threads living for the duration of one solve.
 * Based on: the classic generation-counter barrier (mutex + condition variables). */
#define _XOPEN_SOURCE 700
#include "fem/internal.h"
#include <pthread.h>
#include <time.h>

#define SVAM__MAX_THREADS 64
/* Before sleeping on a condition variable a member polls for a short while: a parallel
 * region of PCG lasts a few hundred microseconds, a futex wake-up costs tens of them. */
#define SVAM__SPIN 1000

#if defined(__GNUC__)
#define LOAD(p) __atomic_load_n((p), __ATOMIC_ACQUIRE)
#define STORE(p, v) __atomic_store_n((p), (v), __ATOMIC_RELEASE)
#if defined(__x86_64__) || defined(__i386__)
#define RELAX() __builtin_ia32_pause()
#else
#define RELAX() ((void)0)
#endif
#define CAN_SPIN 1
#else
#define LOAD(p) (*(p))
#define STORE(p, v) (*(p) = (v))
#define RELAX() ((void)0)
#define CAN_SPIN 0
#endif

struct svam__team {
    int n;                 /* members including the caller */
    int started;           /* worker threads actually running */
    pthread_t thr[SVAM__MAX_THREADS];
    pthread_mutex_t mu;
    pthread_cond_t go;
    pthread_cond_t done;
    unsigned long generation;
    unsigned long pending;
    int quit;
    int sync_ready;        /* mutex and conditions initialised */
    svam__team_fn fn;
    void *arg;
    struct svam__member {
        struct svam__team *team;
        int tid;
    } member[SVAM__MAX_THREADS];
};

/* Poll *p until it differs from old (or quit is set), at most SVAM__SPIN times. */
static void spin_while_equal(const unsigned long *p, unsigned long old, const int *quit)
{
    int i;
    for (i = 0; CAN_SPIN && i < SVAM__SPIN; i++) {
        if (LOAD(p) != old || LOAD(quit))
            return;
        RELAX();
    }
}

static void *team_worker(void *p)
{
    struct svam__member *me = (struct svam__member *)p;
    svam__team *t = me->team;
    unsigned long seen = 0;
    for (;;) {
        svam__team_fn fn;
        void *arg;
        spin_while_equal(&t->generation, seen, &t->quit);
        pthread_mutex_lock(&t->mu);
        while (LOAD(&t->generation) == seen && !LOAD(&t->quit))
            pthread_cond_wait(&t->go, &t->mu);
        if (LOAD(&t->quit)) {
            pthread_mutex_unlock(&t->mu);
            return NULL;
        }
        seen = LOAD(&t->generation);
        fn = t->fn;
        arg = t->arg;
        pthread_mutex_unlock(&t->mu);
        fn(arg, me->tid);
        pthread_mutex_lock(&t->mu);
        STORE(&t->pending, LOAD(&t->pending) - 1);
        if (LOAD(&t->pending) == 0)
            pthread_cond_signal(&t->done);
        pthread_mutex_unlock(&t->mu);
    }
}

svam_status svam__team_create(svam_ctx *ctx, int nthreads, svam__team **out)
{
    svam__team *t;
    int i;
    *out = NULL;
    if (nthreads < 1)
        nthreads = 1;
    if (nthreads > SVAM__MAX_THREADS)
        nthreads = SVAM__MAX_THREADS;
    t = (svam__team *)svam__calloc(ctx, 1, sizeof *t);
    if (!t)
        return svam__nomem(ctx, "thread team");
    t->n = 1;
    if (nthreads > 1) {
        if (pthread_mutex_init(&t->mu, NULL) != 0) {
            svam__free(ctx, t);
            *out = NULL;
            return svam__fail(ctx, SVAM_E_NOMEM, "out of memory (thread team mutex)");
        }
        pthread_cond_init(&t->go, NULL);
        pthread_cond_init(&t->done, NULL);
        t->sync_ready = 1;
        for (i = 1; i < nthreads; i++) {
            t->member[i].team = t;
            t->member[i].tid = i;
            if (pthread_create(&t->thr[i], NULL, team_worker, &t->member[i]) != 0)
                break; /* fewer members: still correct, results do not depend on it */
            t->started++;
        }
        t->n = 1 + t->started;
    }
    *out = t;
    return SVAM_OK;
}

void svam__team_destroy(svam_ctx *ctx, svam__team *t)
{
    int i;
    if (!t)
        return;
    if (t->sync_ready) {
        pthread_mutex_lock(&t->mu);
        STORE(&t->quit, 1);
        pthread_cond_broadcast(&t->go);
        pthread_mutex_unlock(&t->mu);
        for (i = 1; i <= t->started; i++)
            pthread_join(t->thr[i], NULL);
        pthread_cond_destroy(&t->go);
        pthread_cond_destroy(&t->done);
        pthread_mutex_destroy(&t->mu);
    }
    svam__free(ctx, t);
}

int svam__team_size(const svam__team *t)
{
    return t ? t->n : 1;
}

void svam__team_run(svam__team *t, svam__team_fn fn, void *arg)
{
    if (!t || t->n == 1) {
        fn(arg, 0);
        return;
    }
    pthread_mutex_lock(&t->mu);
    t->fn = fn;
    t->arg = arg;
    STORE(&t->pending, (unsigned long)(t->n - 1));
    STORE(&t->generation, LOAD(&t->generation) + 1);
    pthread_cond_broadcast(&t->go);
    pthread_mutex_unlock(&t->mu);
    fn(arg, 0);
    {
        int i;
        for (i = 0; CAN_SPIN && i < SVAM__SPIN && LOAD(&t->pending) != 0; i++)
            RELAX();
    }
    pthread_mutex_lock(&t->mu);
    while (LOAD(&t->pending) > 0)
        pthread_cond_wait(&t->done, &t->mu);
    pthread_mutex_unlock(&t->mu);
}

void svam__team_range(size_t nblocks, int tid, int nthreads, size_t *b0, size_t *b1)
{
    *b0 = nblocks * (size_t)tid / (size_t)nthreads;
    *b1 = nblocks * (size_t)(tid + 1) / (size_t)nthreads;
}

size_t svam__nblocks(size_t n)
{
    return (n + SVAM__BLOCK - 1) / SVAM__BLOCK;
}

double svam__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
