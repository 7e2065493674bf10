/* Drives the C API of double_integrator from C: solves from x0 = (argv[1], argv[2]) with the
 * reference argv[3] at every stage, prints the status, info and plan, then checks the null
 * pointer, invalid input and reset paths. Built and run by tests/capi.rs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "double_integrator.h"

#define NX DOUBLE_INTEGRATOR_REGULATOR_NX
#define NU DOUBLE_INTEGRATOR_REGULATOR_NU
#define NP DOUBLE_INTEGRATOR_REGULATOR_NP
#define N DOUBLE_INTEGRATOR_REGULATOR_N

int main(int argc, char **argv) {
    if (argc != 4) return 2;
    double x0[NX] = {atof(argv[1]), atof(argv[2])};
    double online[(N + 1) * NP];
    for (int k = 0; k <= N; k++) online[k * NP + DOUBLE_INTEGRATOR_REGULATOR_ONLINE_P_REF] = atof(argv[3]);
    double u[N * NU], x[(N + 1) * NX];
    double_integrator_info info;

    double_integrator_regulator_solver *s = double_integrator_regulator_new();
    if (!s) return 3;
    int status = double_integrator_regulator_solve(s, x0, online, u, x, &info);
    printf("status %d %d\niterations %u\nobjective %.17g\n", status, info.status, info.iterations, info.objective);
    printf("u");
    for (int i = 0; i < N * NU; i++) printf(" %.17g", u[i]);
    printf("\nx");
    for (int i = 0; i < (N + 1) * NX; i++) printf(" %.17g", x[i]);
    printf("\n");

    /* Null pointers: a status, nothing written. */
    printf("null_solver %d\n", double_integrator_regulator_solve(NULL, x0, NULL, u, x, &info));
    printf("null_x0 %d %d\n", double_integrator_regulator_solve(s, NULL, NULL, u, x, &info), info.status);
    /* A NaN state: invalid input, the plan left as it was. */
    double before = u[0];
    double bad[NX] = {NAN, 0.0};
    int invalid = double_integrator_regulator_solve(s, bad, NULL, u, x, NULL);
    printf("invalid %d %d\n", invalid, u[0] == before);
    /* Defaults for the online parameters, no outputs but the info. */
    double_integrator_regulator_reset(s);
    printf("defaults %d\n", double_integrator_regulator_solve(s, x0, NULL, NULL, NULL, &info));
    double_integrator_regulator_free(s);
    double_integrator_regulator_free(NULL);
    double_integrator_regulator_reset(NULL);
    return 0;
}
