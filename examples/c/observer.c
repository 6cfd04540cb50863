/* The dobc observer from C: a three-car metro train (the plant and gains of
 * scenarios/metro-b6.json), one strategy, stepped every 20 ms on deterministic signals; prints
 * d_hat at every sample as the bits of each double (hex) and, at the end, as numbers.
 *
 *   observer [tdobc|idobc_oracle|idobc_causal|idobc_robust] [SAMPLES]
 *
 * Build (docs/ffi.md):
 *   cargo build --release -p dobc-ffi
 *   cc -std=c99 -ffp-contract=off -I crates/dobc-ffi/include examples/c/observer.c \
 *      target/release/libdobc_ffi.a -lpthread -ldl -lm -o observer
 *
 * The signals use + - * / only (no libm, no fused multiply-add: -ffp-contract=off), so the
 * Rust test crates/dobc-ffi/tests/c_example.rs computes the same inputs bit for bit and
 * checks every printed d_hat against the Rust observer. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dobc.h"

#define M 3
#define NX (2 * M)

/* The linear error model of an M-car train: X = [positions, speeds],
 * A = [[0, I], [-kappa M^-1 T, -diag(b)]] (T the coupler chain), B = [0; M^-1],
 * L = l_b [0, I], Bplus = (B^T B)^-1 B^T = [0, M]. */
static const double mass = 64765.0, kappa = 80000.0, drag = 0.0622, l_b = 30000.0;

static void plant(double A[NX * NX], double B[NX * M], double L[M * NX], double Bplus[M * NX]) {
    memset(A, 0, sizeof(double) * NX * NX);
    memset(B, 0, sizeof(double) * NX * M);
    memset(L, 0, sizeof(double) * M * NX);
    memset(Bplus, 0, sizeof(double) * M * NX);
    for (int i = 0; i < M; i++) {
        A[i * NX + M + i] = 1.0;
        double deg = (i == 0 || i == M - 1) ? 1.0 : 2.0;
        A[(M + i) * NX + i] = -(kappa * deg) / mass;
        if (i > 0) A[(M + i) * NX + i - 1] = kappa / mass;
        if (i < M - 1) A[(M + i) * NX + i + 1] = kappa / mass;
        A[(M + i) * NX + M + i] = -drag;
        B[(M + i) * M + i] = 1.0 / mass;
        L[i * NX + M + i] = l_b;
        Bplus[i * NX + M + i] = mass;
    }
}

/* A 64-bit linear congruential generator; (s >> 11) * 2^-53 is exact. Returns [-1, 1). */
static uint64_t rng = 42;
static double noise(void) {
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return 2.0 * ((double)(rng >> 11) * (1.0 / 9007199254740992.0)) - 1.0;
}

/* A triangle wave in [-1, 1) with a period of 200 samples, exact. */
static double tri(int k) { return (double)(k % 200 - 100) / 100.0; }

static int check(DobcStatus s, const char *what) {
    if (s == DOBC_STATUS_OK) return 0;
    char msg[256];
    dobc_last_error(msg, sizeof msg);
    fprintf(stderr, "%s: %s (%s)\n", what, dobc_status_message((int)s), msg);
    return 1;
}

int main(int argc, char **argv) {
    const char *name = argc > 1 ? argv[1] : "idobc_causal";
    int samples = argc > 2 ? atoi(argv[2]) : 500;
    DobcStrategy strategy = {0};
    strategy.c = 20000.0;     /* N/s */
    strategy.delta = 50.0;    /* N */
    strategy.ell = 20.0;      /* 1/s */
    strategy.noise_gain = 2.0;
    strategy.noise_tau_s = 1.0;
    if (strcmp(name, "tdobc") == 0) strategy.kind = DOBC_STRATEGY_KIND_TDOBC;
    else if (strcmp(name, "idobc_oracle") == 0) strategy.kind = DOBC_STRATEGY_KIND_IDOBC_ORACLE;
    else if (strcmp(name, "idobc_causal") == 0) strategy.kind = DOBC_STRATEGY_KIND_IDOBC_CAUSAL;
    else if (strcmp(name, "idobc_robust") == 0) strategy.kind = DOBC_STRATEGY_KIND_IDOBC_ROBUST;
    else {
        fprintf(stderr, "strategy: unknown %s, expected tdobc, idobc_oracle, idobc_causal or idobc_robust\n", name);
        return 2;
    }

    double A[NX * NX], B[NX * M], L[M * NX], Bplus[M * NX];
    plant(A, B, L, Bplus);
    double x[NX];
    for (int i = 0; i < NX; i++) x[i] = 0.02 * noise();

    DobcObserver *obs = NULL;
    if (check(dobc_observer_new_from_plant(M, NX, &strategy, A, NX * NX, B, NX * M, L, M * NX,
                                           Bplus, M * NX, x, NX, &obs),
              "dobc_observer_new_from_plant"))
        return 1;

    /* A wrong length is refused with a message naming the array. */
    if (dobc_observer_step(obs, 0.02, x, NX - 1, x, M, NULL, 0) != DOBC_STATUS_WRONG_LENGTH) {
        fprintf(stderr, "a short x was not refused\n");
        return 1;
    }

    const double dt = 0.02;
    double w[M], e[M], d_hat[M];
    for (int k = 1; k <= samples; k++) {
        for (int i = 0; i < NX; i++) x[i] = 0.01 * tri(k + 17 * i) + 0.001 * noise();
        for (int i = 0; i < M; i++) w[i] = 5000.0 * tri(3 * k + 50 * i);
        for (int i = 0; i < M; i++) e[i] = 80.0 * noise();
        /* e_true is read by the oracle only; the others get NULL. */
        const double *e_true = strategy.kind == DOBC_STRATEGY_KIND_IDOBC_ORACLE ? e : NULL;
        if (check(dobc_observer_step(obs, dt, x, NX, w, M, e_true, e_true ? M : 0),
                  "dobc_observer_step") ||
            check(dobc_observer_d_hat(obs, d_hat, M), "dobc_observer_d_hat"))
            return 1;
        printf("d_hat %d", k);
        for (int i = 0; i < M; i++) {
            uint64_t bits;
            memcpy(&bits, &d_hat[i], sizeof bits);
            printf(" %016" PRIx64, bits);
        }
        printf("\n");
    }
    printf("%s after %d samples: d_hat =", name, samples);
    for (int i = 0; i < M; i++) printf(" %.6g", d_hat[i]);
    printf(" N\n");

    /* Reset: d_hat is 0 again. */
    if (check(dobc_observer_reset(obs, x, NX), "dobc_observer_reset") ||
        check(dobc_observer_d_hat(obs, d_hat, M), "dobc_observer_d_hat"))
        return 1;
    printf("after reset: d_hat = %g %g %g\n", d_hat[0], d_hat[1], d_hat[2]);
    dobc_observer_free(obs);
    return 0;
}
