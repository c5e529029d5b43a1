/* The slingshot-web physics (MODEL.md): parameters, forces, derivatives, energies, Jacobian.
 *
 * Plain C with no FMI types and no global state: everything a function needs comes in through its
 * arguments, so any number of instances can run side by side in one process and in threads.
 */
#ifndef SLINGSHOT_MODEL_H
#define SLINGSHOT_MODEL_H

/* with a function prefix (fmu_prefix.h) */
#include "fmu_prefix.h"
#define model_derive FMU_NAME(model_derive)
#define model_check_inputs FMU_NAME(model_check_inputs)
#define model_check_consistency FMU_NAME(model_check_consistency)
#define model_stretches FMU_NAME(model_stretches)
#define model_derivatives FMU_NAME(model_derivatives)
#define model_outputs FMU_NAME(model_outputs)
#define model_jacobian FMU_NAME(model_jacobian)
#define model_input_jacobian FMU_NAME(model_input_jacobian)
#define model_release_state FMU_NAME(model_release_state)

#include <stdbool.h>

/* State vector: x, vx, y, vy and the energy dissipated by drag. */
enum { IX = 0, IVX = 1, IY = 2, IVY = 3, IEDISS = 4, N_STATES = 5 };

/* The three silk lines; their stretches are the event indicators. */
enum { LINE_RADIAL1 = 0, LINE_RADIAL2 = 1, LINE_TENSION = 2, N_LINES = 3 };

typedef struct {
    double mass, spiderDiameter, bodyLength, spiderDragCoefficient;
    int radialCount;
    double radialE, radialDiameter, radialRestLength, radialLength, radialStiffnessScale,
        radialXFactor;
    int captureSegments;
    double captureSegmentLength;
    double tensionE, tensionDiameter, tensionRestLength, tensionStiffnessScale;
    double airViscosity, airDensity, webDragScale;
    bool trueTensionDirection, dragOpposesVelocity, signedQuadraticDrag;
    double x0, y0, releaseTime, tolerance;
} ModelParameters;

/* Coefficients derived from the parameters (calculated parameters of the FMU). */
typedef struct {
    double Kr, Kt, Cw, Cs;
} ModelDerived;

typedef struct {
    double forceX, forceY, tensionRestLengthChange;
} ModelInputs;

/* Everything the FMU reports; forces are those acting on the spider. */
typedef struct {
    double x, vx, y, vy, energyDissipated;
    double ax, ay;
    double radial1X, radial1Y, radial2X, radial2Y, tensionX, tensionY;
    double webDragX, webDragY, spiderDragX, spiderDragY;
    double stretchRadial1, stretchRadial2, stretchTension;
    bool tautRadial1, tautRadial2, tautTension;
    double energyKinetic, energyElastic, powerDissipation;
} ModelOutputs;

/* Derived coefficients Kr, Kt, Cw, Cs from the parameters (MODEL.md sections 2 and 3). */
ModelDerived model_derive(const ModelParameters *p);

/* Checks that the inputs keep the web valid (the tension line keeps a positive rest length).
 * Returns NULL when they do, else a static message naming the problem. */
const char *model_check_inputs(const ModelParameters *p, const ModelInputs *u);

/* Checks that the parameters and inputs together describe a web that can be simulated.
 * Returns NULL when they do, else a static message naming the problem. */
const char *model_check_consistency(const ModelParameters *p, const ModelInputs *u);

/* Line stretches (length minus rest length) at a position. */
void model_stretches(const ModelParameters *p, const ModelInputs *u, double x, double y,
                     double stretch[N_LINES]);

/* Time derivative of the state while the spider moves freely. */
void model_derivatives(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                       const double s[N_STATES], double ds[N_STATES]);

/* Every output at a state; held == true while the spider holds the web still (before release). */
void model_outputs(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                   const double s[N_STATES], bool held, ModelOutputs *o);

/* Analytic Jacobian of the free-motion derivatives: J[i][j] = d ds[i] / d s[j]. */
void model_jacobian(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                    const double s[N_STATES], double J[N_STATES][N_STATES]);

/* Sensitivity of the derivatives to the inputs: B[i][k] = d ds[i] / d u[k], k = fx, fy, dL. */
void model_input_jacobian(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                          const double s[N_STATES], double B[N_STATES][3]);

/* Initial state at release (x0, y0, at rest, nothing dissipated). */
void model_release_state(const ModelParameters *p, double s[N_STATES]);

#endif
