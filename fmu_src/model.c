/* The slingshot-web physics: the one place where MODEL.md's equations are written down. */
#include "model.h"

#include <math.h>
#include <stddef.h>

#define PI 3.14159265358979323846

ModelDerived model_derive(const ModelParameters *p) {
    ModelDerived d;
    const double radialArea = PI * p->radialDiameter * p->radialDiameter / 4.0;
    const double tensionArea = PI * p->tensionDiameter * p->tensionDiameter / 4.0;
    const double radialTotal = p->radialCount * p->radialLength;
    const double captureTotal = p->radialCount * p->captureSegments * p->captureSegmentLength;
    d.Kr = p->radialStiffnessScale * p->radialCount * p->radialE * radialArea / p->radialRestLength;
    d.Kt = p->tensionStiffnessScale * p->tensionE * tensionArea / p->tensionRestLength;
    d.Cw = p->webDragScale * 4.0 * PI * p->airViscosity * (radialTotal + captureTotal);
    d.Cs = 0.5 * p->spiderDragCoefficient * p->airDensity * (PI / 4.0) * p->spiderDiameter *
           p->spiderDiameter;
    return d;
}

/* Rest length of the tension line after the spider's own change to it. */
static double tension_rest_length(const ModelParameters *p, const ModelInputs *u) {
    return p->tensionRestLength + u->tensionRestLengthChange;
}

const char *model_check_inputs(const ModelParameters *p, const ModelInputs *u) {
    if (!(tension_rest_length(p, u) >= 1e-6))
        return "tension.restLength + input.tensionRestLengthChange must stay above 1e-6 m: "
               "reduce the rest-length change or lengthen the line";
    return NULL;
}

const char *model_check_consistency(const ModelParameters *p, const ModelInputs *u) {
    const double minLength = 1e-9;
    const double Lre = p->radialRestLength, Lte = p->tensionRestLength;
    const char *inputProblem = model_check_inputs(p, u);
    if (inputProblem) return inputProblem;
    if (hypot(Lre + p->x0, p->y0) < minLength || hypot(Lre - p->x0, p->y0) < minLength)
        return "the release point (release.x0, release.y0) lies on a radial anchor: "
               "move it inside the web";
    if (hypot(p->x0, Lte + p->y0) < minLength)
        return "the release point (release.x0, release.y0) lies on the tension-line anchor: "
               "move it inside the web";
    return NULL;
}

/* Silk pulls only: f(D) = D for a stretched line, 0 for a slack one. */
static double pull(double stretch) { return stretch > 0.0 ? stretch : 0.0; }

/* Slope of pull(); 0.5 at exactly zero stretch, as the reference Heaviside. */
static double pull_slope(double stretch) {
    return stretch > 0.0 ? 1.0 : (stretch < 0.0 ? 0.0 : 0.5);
}

/* A line's stretch l - L from l^2 - L^2 written out in the position (lengthSquaredExcess):
 * (l^2 - L^2) / (l + L) is the same number without the cancellation of l - L, which near the
 * rest length loses every digit but the last few (l - L jumps in steps of the rounding of l, some
 * 7e-18 m, and is exactly 0 over whole stretches of states where the true stretch is not). */
static double stretch_of(double lengthSquaredExcess, double length, double restLength) {
    return lengthSquaredExcess / (length + restLength);
}

/* Geometry of the three lines at a position. */
typedef struct {
    double lr1, lr2, lt;       /* line lengths */
    double c1, s1, c2, s2;     /* radial direction terms (MODEL.md section 1) */
    double st, ct;             /* tension direction terms (ct as chosen by the formulation) */
    double stretch[N_LINES];
    double tensionRest, Kt;    /* current rest length and stiffness of the tension line */
} Geometry;

static Geometry geometry(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                         double x, double y) {
    Geometry g;
    const double Lre = p->radialRestLength, Lte = p->tensionRestLength;
    g.lr1 = hypot(Lre + x, y);
    g.lr2 = hypot(Lre - x, y);
    g.lt = hypot(x, Lte + y);
    g.c1 = (Lre + x) / g.lr1;
    g.s1 = y / g.lr1;
    g.c2 = (Lre - x) / g.lr2;
    g.s2 = y / g.lr2;
    g.st = x / g.lt;
    g.ct = (p->trueTensionDirection ? (Lte + y) : (Lte - y)) / g.lt;
    g.tensionRest = tension_rest_length(p, u);
    /* K = E A / L: a line paid out or reeled in changes its stiffness with its rest length */
    g.Kt = d->Kt * Lte / g.tensionRest;
    g.stretch[LINE_RADIAL1] = stretch_of(x * (2.0 * Lre + x) + y * y, g.lr1, Lre);
    g.stretch[LINE_RADIAL2] = stretch_of(y * y - x * (2.0 * Lre - x), g.lr2, Lre);
    g.stretch[LINE_TENSION] =
        stretch_of(x * x + (y - u->tensionRestLengthChange) * (2.0 * Lte + y +
                                                                u->tensionRestLengthChange),
                   g.lt, g.tensionRest);
    return g;
}

void model_stretches(const ModelParameters *p, const ModelInputs *u, double x, double y,
                     double stretch[N_LINES]) {
    const ModelDerived unused = {0.0, 1.0, 0.0, 0.0};
    const Geometry g = geometry(p, &unused, u, x, y);
    for (int i = 0; i < N_LINES; i++) stretch[i] = g.stretch[i];
}

/* Forces on the spider at a state, split by origin. */
typedef struct {
    double radial1[2], radial2[2], tension[2], webDrag[2], spiderDrag[2];
} Forces;

/* Quadratic drag law of the projected (reference) formulation and its slope. */
static double projected_quadratic(const ModelParameters *p, double v) {
    return p->signedQuadraticDrag ? v * fabs(v) : v * v;
}
static double projected_quadratic_slope(const ModelParameters *p, double v) {
    return p->signedQuadraticDrag ? 2.0 * fabs(v) : 2.0 * v;
}

static Forces forces(const ModelParameters *p, const ModelDerived *d, const Geometry *g,
                     double vx, double vy) {
    Forces f;
    const double kx = p->radialXFactor, half = 0.5 * d->Kr;
    const double f1 = half * pull(g->stretch[LINE_RADIAL1]);
    const double f2 = half * pull(g->stretch[LINE_RADIAL2]);
    const double ft = g->Kt * pull(g->stretch[LINE_TENSION]);
    f.radial1[0] = -kx * f1 * g->c1;
    f.radial1[1] = -f1 * g->s1;
    f.radial2[0] = kx * f2 * g->c2;
    f.radial2[1] = -f2 * g->s2;
    f.tension[0] = -ft * g->st;
    f.tension[1] = -ft * g->ct;
    if (p->dragOpposesVelocity) {
        const double speed = hypot(vx, vy);
        f.webDrag[0] = -0.5 * d->Cw * vx;
        f.webDrag[1] = -0.5 * d->Cw * vy;
        f.spiderDrag[0] = -d->Cs * speed * vx;
        f.spiderDrag[1] = -d->Cs * speed * vy;
    } else {
        const double S = 0.25 * (g->s1 + g->s2), C = 0.25 * (g->c1 + g->c2);
        f.webDrag[0] = -d->Cw * vx * S;
        f.webDrag[1] = -d->Cw * vy * C;
        f.spiderDrag[0] = -d->Cs * projected_quadratic(p, vx) * S;
        f.spiderDrag[1] = -d->Cs * projected_quadratic(p, vy) * C;
    }
    return f;
}

/* Inline: the two totals stay in registers for the division by the mass (stored as two 8-byte
 * halves and read back as one 16-byte pair they would wait for the stores to retire). */
static inline void sum_forces(const Forces *f, const ModelInputs *u, double total[2]) {
    for (int k = 0; k < 2; k++)
        total[k] = f->radial1[k] + f->radial2[k] + f->tension[k] + f->webDrag[k] +
                   f->spiderDrag[k];
    total[0] += u->forceX;
    total[1] += u->forceY;
}

static double drag_power(const Forces *f, double vx, double vy) {
    return -((f->webDrag[0] + f->spiderDrag[0]) * vx + (f->webDrag[1] + f->spiderDrag[1]) * vy);
}

void model_derivatives(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                       const double s[N_STATES], double ds[N_STATES]) {
    const Geometry g = geometry(p, d, u, s[IX], s[IY]);
    const Forces f = forces(p, d, &g, s[IVX], s[IVY]);
    double total[2];
    sum_forces(&f, u, total);
    ds[IX] = s[IVX];
    ds[IVX] = total[0] / p->mass;
    ds[IY] = s[IVY];
    ds[IVY] = total[1] / p->mass;
    ds[IEDISS] = drag_power(&f, s[IVX], s[IVY]);
}

void model_outputs(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                   const double s[N_STATES], bool held, ModelOutputs *o) {
    const Geometry g = geometry(p, d, u, s[IX], s[IY]);
    const Forces f = forces(p, d, &g, s[IVX], s[IVY]);
    double total[2];
    sum_forces(&f, u, total);
    o->x = s[IX];
    o->vx = s[IVX];
    o->y = s[IY];
    o->vy = s[IVY];
    o->energyDissipated = s[IEDISS];
    /* while held, the spider's grip balances the line forces */
    o->ax = held ? 0.0 : total[0] / p->mass;
    o->ay = held ? 0.0 : total[1] / p->mass;
    o->radial1X = f.radial1[0];
    o->radial1Y = f.radial1[1];
    o->radial2X = f.radial2[0];
    o->radial2Y = f.radial2[1];
    o->tensionX = f.tension[0];
    o->tensionY = f.tension[1];
    o->webDragX = f.webDrag[0];
    o->webDragY = f.webDrag[1];
    o->spiderDragX = f.spiderDrag[0];
    o->spiderDragY = f.spiderDrag[1];
    o->stretchRadial1 = g.stretch[LINE_RADIAL1];
    o->stretchRadial2 = g.stretch[LINE_RADIAL2];
    o->stretchTension = g.stretch[LINE_TENSION];
    o->tautRadial1 = g.stretch[LINE_RADIAL1] > 0.0;
    o->tautRadial2 = g.stretch[LINE_RADIAL2] > 0.0;
    o->tautTension = g.stretch[LINE_TENSION] > 0.0;
    o->energyKinetic = 0.5 * p->mass * (s[IVX] * s[IVX] + s[IVY] * s[IVY]);
    {
        const double e1 = pull(g.stretch[LINE_RADIAL1]), e2 = pull(g.stretch[LINE_RADIAL2]);
        const double et = pull(g.stretch[LINE_TENSION]);
        o->energyElastic = 0.25 * d->Kr * (e1 * e1 + e2 * e2) + 0.5 * g.Kt * et * et;
    }
    o->powerDissipation = held ? 0.0 : drag_power(&f, s[IVX], s[IVY]);
}

/* d/d(x, y) of a line's pull -k f(D) r/|r| toward its anchor, r the vector anchor -> spider,
 * with the force direction h (= r, or the reference tension direction) and dh/dpos = H. */
static void line_force_gradient(double k, double stretch, const double r[2], double l,
                                const double h[2], const double H[2][2], double G[2][2]) {
    const double f = pull(stretch), fs = pull_slope(stretch);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            G[i][j] = -k * (fs * h[i] * r[j] / (l * l) + f * (H[i][j] / l - h[i] * r[j] / (l * l * l)));
}

/* Gradient of the silk lines' force on the spider with respect to the position. */
static void line_gradients(const ModelParameters *p, const ModelDerived *d, const Geometry *g,
                           double x, double y, double Lp[2][2]) {
    const double Lre = p->radialRestLength, Lte = p->tensionRestLength, kx = p->radialXFactor;
    const double I[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
    const double refH[2][2] = {{1.0, 0.0}, {0.0, -1.0}};
    const double r1[2] = {x + Lre, y}, r2[2] = {x - Lre, y}, rt[2] = {x, Lte + y};
    const double ht[2] = {x, p->trueTensionDirection ? Lte + y : Lte - y};
    double G1[2][2], G2[2][2], Gt[2][2];
    line_force_gradient(0.5 * d->Kr, g->stretch[LINE_RADIAL1], r1, g->lr1, r1, I, G1);
    line_force_gradient(0.5 * d->Kr, g->stretch[LINE_RADIAL2], r2, g->lr2, r2, I, G2);
    line_force_gradient(g->Kt, g->stretch[LINE_TENSION], rt, g->lt, ht,
                        p->trueTensionDirection ? I : refH, Gt);
    for (int j = 0; j < 2; j++) {
        Lp[0][j] = kx * (G1[0][j] + G2[0][j]) + Gt[0][j];
        Lp[1][j] = G1[1][j] + G2[1][j] + Gt[1][j];
    }
}

/* Gradients of the drag force on the spider: Dp with respect to the position, Dv to the velocity. */
static void drag_gradients(const ModelParameters *p, const ModelDerived *d, const Geometry *g,
                           double x, double y, double vx, double vy, double Dp[2][2],
                           double Dv[2][2]) {
    const double Lre = p->radialRestLength;
    if (p->dragOpposesVelocity) {
        const double v[2] = {vx, vy}, speed = hypot(vx, vy);
        const double c = 0.5 * d->Cw + d->Cs * speed;
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++) {
                Dp[i][j] = 0.0; /* this drag does not depend on the position */
                Dv[i][j] = -((i == j ? c : 0.0) + (speed > 0.0 ? d->Cs * v[i] * v[j] / speed : 0.0));
            }
        return;
    }
    {
        const double l13 = g->lr1 * g->lr1 * g->lr1, l23 = g->lr2 * g->lr2 * g->lr2;
        const double dS[2] = {-y * (Lre + x) / l13 + y * (Lre - x) / l23,
                              (Lre + x) * (Lre + x) / l13 + (Lre - x) * (Lre - x) / l23};
        const double dC[2] = {y * y / l13 - y * y / l23,
                              -(Lre + x) * y / l13 - (Lre - x) * y / l23};
        const double qx = d->Cw * vx + d->Cs * projected_quadratic(p, vx);
        const double qy = d->Cw * vy + d->Cs * projected_quadratic(p, vy);
        const double S = g->s1 + g->s2, C = g->c1 + g->c2;
        for (int j = 0; j < 2; j++) {
            Dp[0][j] = -0.25 * qx * dS[j];
            Dp[1][j] = -0.25 * qy * dC[j];
        }
        Dv[0][0] = -0.25 * (d->Cw + d->Cs * projected_quadratic_slope(p, vx)) * S;
        Dv[0][1] = 0.0;
        Dv[1][0] = 0.0;
        Dv[1][1] = -0.25 * (d->Cw + d->Cs * projected_quadratic_slope(p, vy)) * C;
    }
}

void model_jacobian(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                    const double s[N_STATES], double J[N_STATES][N_STATES]) {
    const Geometry g = geometry(p, d, u, s[IX], s[IY]);
    const Forces f = forces(p, d, &g, s[IVX], s[IVY]);
    const int pos[2] = {IX, IY}, vel[2] = {IVX, IVY};
    const double v[2] = {s[IVX], s[IVY]};
    const double drag[2] = {f.webDrag[0] + f.spiderDrag[0], f.webDrag[1] + f.spiderDrag[1]};
    double Lp[2][2], Dp[2][2], Dv[2][2];
    line_gradients(p, d, &g, s[IX], s[IY], Lp);
    drag_gradients(p, d, &g, s[IX], s[IY], s[IVX], s[IVY], Dp, Dv);
    for (int i = 0; i < N_STATES; i++)
        for (int j = 0; j < N_STATES; j++) J[i][j] = 0.0;
    J[IX][IVX] = 1.0;
    J[IY][IVY] = 1.0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            J[vel[i]][pos[j]] = (Lp[i][j] + Dp[i][j]) / p->mass;
            J[vel[i]][vel[j]] = Dv[i][j] / p->mass;
        }
    /* dissipated power P = -drag . v */
    for (int j = 0; j < 2; j++) {
        J[IEDISS][pos[j]] = -(Dp[0][j] * v[0] + Dp[1][j] * v[1]);
        J[IEDISS][vel[j]] = -(drag[j] + Dv[0][j] * v[0] + Dv[1][j] * v[1]);
    }
}

void model_input_jacobian(const ModelParameters *p, const ModelDerived *d, const ModelInputs *u,
                          const double s[N_STATES], double B[N_STATES][3]) {
    const Geometry g = geometry(p, d, u, s[IX], s[IY]);
    /* F_t = -Kt(L) pull(lt - L) (st, ct) with Kt(L) = Kt0 Lte / L: dF_t/dL = Kt(L) Theta lt (st, ct) / L */
    const double dFdL = g.Kt * pull_slope(g.stretch[LINE_TENSION]) * g.lt / g.tensionRest;
    for (int i = 0; i < N_STATES; i++)
        for (int k = 0; k < 3; k++) B[i][k] = 0.0;
    B[IVX][0] = 1.0 / p->mass;
    B[IVY][1] = 1.0 / p->mass;
    B[IVX][2] = dFdL * g.st / p->mass;
    B[IVY][2] = dFdL * g.ct / p->mass;
}

void model_release_state(const ModelParameters *p, double s[N_STATES]) {
    s[IX] = p->x0;
    s[IVX] = 0.0;
    s[IY] = p->y0;
    s[IVY] = 0.0;
    s[IEDISS] = 0.0;
}
