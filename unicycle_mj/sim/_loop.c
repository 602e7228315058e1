// The MuJoCo closed loop between two output samples, compiled (see compiled.py).
//
// The same arithmetic as the Python loop, in the same order, so that both give the same
// trajectory: the state map of unicycle_mj.sim.state.read_state, the contact point P' (12) of
// analytic.equations.contact_point, its projection on the path (Newton from an extrapolated s,
// as analytic.paths.Path.locate_scalar; the global search is a call back into Python), the
// linear law u = -K y (23) and mj_step. In continuous mode the law is evaluated wherever
// MuJoCo evaluates the dynamics (mjcb_control, called at every stage of RK4); in held mode it
// is evaluated every `hold_steps` steps and held in between.
//
// Built at first use by compiled.py against the headers and the libmujoco of the installed
// mujoco package. No Python headers: the Fresnel integrals come from scipy through a pointer.
//
// Re-entrant: runs in several threads at once each step their own mjData. MuJoCo's callbacks
// are process-wide, so this file never writes them: the caller holds mjcb_control at
// ucm_control and mju_user_warning at ucm_quiet while any run steps
// (unicycle_mj.sim.simulate's held-while-running slots), and ucm_control serves the run of
// its own thread (a thread-local context), for that run's mjData only.

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define UCM_VERSION 8

enum { UCM_CONTINUOUS = 0, UCM_HELD = 1 };
enum { UCM_PATH_PIECES = 0, UCM_PATH_STRAIGHT = 1, UCM_PATH_CIRCLE = 2 };
enum { UCM_OK = 0, UCM_WARNING = 1, UCM_CALLBACK_ERROR = 2, UCM_FLAGGED = 3 };

// one row of the piece table (analytic.paths.Clothoid, its PieceTable): kappa = k0 + c u, u = s - s0;
// P_NODES > 0: a nearly circular clothoid integrated by Gauss-Legendre quadrature from
// P_NODES positions (x, y) spaced P_H apart, the first at row P_FIRST of the node table
enum {
  P_S0, P_X0, P_Y0, P_PSI0, P_K0, P_C, P_SG, P_A, P_SHIFT, P_FR, P_FI, P_S0F, P_C0F,
  P_NODES, P_FIRST, P_H, UCM_PIECE_FIELDS
};
#define N_GAUSS 24

#define PI 3.141592653589793  // math.pi
#define NEWTON_TOL 1e-12
#define NEWTON_MAX_ITER 30
#define MIN_DENOMINATOR 0.1
#define N_X 10
#define N_Q 3
#define N_ROW (N_X + N_Q + 3)  // State, PathState, u, x_P', y_P'

typedef void (*ucm_fresnel)(double x, double* S, double* C);
// global projection of (px, py): writes s, eps, psi_des; returns 0, or nonzero on an error
typedef int (*ucm_global)(double px, double py, double* out);

typedef struct {
  // ---- set once by compiled.py (mirrored there as a ctypes Structure)
  const mjModel* m;
  mjData* d;
  int mode;            // UCM_CONTINUOUS or UCM_HELD
  int hold_steps;      // held: steps per control period
  int actuator;        // index of u in d->ctrl
  int path_kind;       // UCM_PATH_*
  int n_pieces;
  int n_rows;          // rows of the record arrays
  double radius;       // R [m]
  double gains[6];     // K for y = (w1, sigma_r, tilt, r, eps, theta)
  double path[6];      // straight: x0, y0, psi0; circle: radius, psi0, cx, cy, lap
  const double* pieces;  // n_pieces x UCM_PIECE_FIELDS
  const double* starts;  // n_pieces: where each piece starts (bisect)
  const double* nodes;   // quadrature pieces' positions, (x, y) rows
  double gauss[2 * N_GAUSS];  // the rule on [0, 1]: (node, weight) pairs
  ucm_fresnel fresnel;
  ucm_global global_project;
  double* rec;          // n_rows x N_ROW
  double* rec_qpos;     // n_rows x nq
  double* rec_qvel;     // n_rows x nv
  double* rec_margin;   // n_rows: 1 - kappa(s) eps at each sample
  double tilt_limit;    // a sample with |tilt| >= this is flagged (the run fell)
  double frame_margin;  // ... and one with 1 - kappa(s) eps <= this (the path frame singular)
  double slider_limit;  // ... and one with |r| >= this (the slider at the axle's end)
  double* rec_reaction;  // n_rows x 3: (N, F_lon, F_lat) at each sample
  int contact_ids[3];   // the geoms wheel_contact and ground, the body wheel
  // ---- loop state
  int row;              // the next row to record
  int have_x;           // x holds a previous state (for unwrapping psi, phi)
  int have_hint;        // 0: no evaluation yet; 1: (t1, s1); 2: also (t0, s0)
  int cached;           // x is the recorded state: its first stage or step reuses the law there
  int error;            // a callback failed
  int n_reactions;      // rows whose contact force has been read
  long long step;       // steps taken since the start
  double x[N_X];        // the last evaluated State
  double q[N_Q];        // its PathState
  double u;             // the force applied now [N]
  double kappa;         // kappa(s) at q
  double xp, yp;        // contact point P' of x
  double t1, s1, t0, s0;  // the hint's history: the last two evaluation times and s
  double pre_qpos[8];   // the state at the start of the last step (a failure report)
  double pre_qvel[7];
  double pre_time;
} ucm_ctx;

int ucm_version(void) { return UCM_VERSION; }
int ucm_sizeof_ctx(void) { return (int)sizeof(ucm_ctx); }
int ucm_piece_fields(void) { return UCM_PIECE_FIELDS; }

// ------------------------------------------------------------------------ Python arithmetic

// Python's float modulo a % b (sign of b)
static double py_mod(double a, double b) {
  double mod = fmod(a, b);
  if (mod) {
    if ((b < 0) != (mod < 0)) mod += b;
  } else {
    mod = copysign(0.0, b);
  }
  return mod;
}

// analytic.paths.wrap_angle for a float
static double wrap_angle(double a) {
  if (-PI < a && a <= PI) return a;
  a = PI - py_mod(PI - a, 2.0 * PI);
  return a <= -PI ? a + 2.0 * PI : a;
}

// unicycle_mj.sim.state._unwrap_scalar
static double unwrap(double angle, double reference) {
  return reference + py_mod(angle - reference + PI, 2.0 * PI) - PI;
}

// Python's max(a, b) for floats: a unless b > a
static double py_max(double a, double b) { return b > a ? b : a; }

// ------------------------------------------------------------------------ the path

// Python's bisect.bisect_right(starts, s)
static int bisect_right(const double* a, int n, double s) {
  int lo = 0, hi = n;
  while (lo < hi) {
    int mid = (lo + hi) / 2;
    if (s < a[mid]) hi = mid; else lo = mid + 1;
  }
  return lo;
}

// (x, y, psi_des, kappa) at s: Path.frame_scalar of each path type
static void frame(const ucm_ctx* c, double s, double* out) {
  if (c->path_kind == UCM_PATH_STRAIGHT) {
    double psi0 = c->path[2];
    out[0] = c->path[0] + s * cos(psi0);
    out[1] = c->path[1] + s * sin(psi0);
    out[2] = psi0;
    out[3] = 0.0;
    return;
  }
  if (c->path_kind == UCM_PATH_CIRCLE) {
    double r = c->path[0], psi = c->path[1] + s / r;
    out[0] = c->path[2] + r * sin(psi);
    out[1] = c->path[3] - r * cos(psi);
    out[2] = psi;
    out[3] = 1.0 / r;
    return;
  }
  int i = bisect_right(c->starts, c->n_pieces, s) - 1;
  if (i < 0) i = 0;
  const double* p = c->pieces + (size_t)i * UCM_PIECE_FIELDS;
  double u = s - p[P_S0], k0 = p[P_K0], cc = p[P_C], psi0 = p[P_PSI0];
  double dx, dy;
  out[2] = psi0 + u * (k0 + 0.5 * cc * u);
  out[3] = k0 + cc * u;
  int n_nodes = (int)p[P_NODES];
  if (n_nodes > 0) {
    // Clothoid.evaluate_scalar's quadrature from the node before u
    double h = p[P_H], qu = u / h;
    long j;
    if (!isfinite(qu) || qu <= 0) j = 0;
    else if (qu >= n_nodes - 2) j = n_nodes - 2;
    else j = (long)qu;
    double t0 = j * h, du = u - j * h, acc_c = 0.0, acc_s = 0.0;
    for (int g = 0; g < N_GAUSS; g++) {
      double t = t0 + du * c->gauss[2 * g];
      double ang = psi0 + t * (k0 + 0.5 * cc * t);
      acc_c += c->gauss[2 * g + 1] * cos(ang);
      acc_s += c->gauss[2 * g + 1] * sin(ang);
    }
    const double* z = c->nodes + 2 * ((size_t)p[P_FIRST] + j);
    out[0] = z[0] + 0.5 * du * acc_c;
    out[1] = z[1] + 0.5 * du * acc_s;
    return;
  }
  if (cc != 0.0) {
    // dz = factor ((C - C0) + i sg (S - S0))
    double S, C;
    c->fresnel(p[P_A] * (u + p[P_SHIFT]), &S, &C);
    double wr = C - p[P_C0F], wi = p[P_SG] * (S - p[P_S0F]);
    dx = p[P_FR] * wr - p[P_FI] * wi;
    dy = p[P_FR] * wi + p[P_FI] * wr;
  } else if (k0 != 0.0) {
    // circular arc: u exp(i (psi0 + k0 u / 2)) sinc(k0 u / (2 pi))
    double ang = psi0 + 0.5 * k0 * u, y = k0 * u / (2.0 * PI);
    double sinc = y == 0.0 ? 1.0 : sin(PI * y) / (PI * y);
    dx = u * cos(ang) * sinc;
    dy = u * sin(ang) * sinc;
  } else {
    dx = u * cos(psi0);
    dy = u * sin(psi0);
  }
  out[0] = p[P_X0] + dx;
  out[1] = p[P_Y0] + dy;
}

// (s, eps, psi_des, kappa) of the path point closest to (px, py): Path.locate_scalar.
// Returns 0, or nonzero when the global search (a Python callback) failed.
static int locate(ucm_ctx* c, double px, double py, int have_hint, double hint, double* out) {
  double f[4];
  if (c->path_kind == UCM_PATH_STRAIGHT) {
    double dx = px - c->path[0], dy = py - c->path[1];
    double cs = cos(c->path[2]), sn = sin(c->path[2]);
    out[0] = dx * cs + dy * sn;
    out[1] = dy * cs - dx * sn;
    out[2] = c->path[2];
    out[3] = 0.0;
    return 0;
  }
  if (c->path_kind == UCM_PATH_CIRCLE) {
    // Circle._closed_form: the direction of P' from the centre gives s; the lap nearest the hint
    double r = c->path[0], lap = c->path[4];
    double dx = px - c->path[2], dy = py - c->path[3];
    double sign = copysign(1.0, r);
    double eps = r - sign * sqrt(dx * dx + dy * dy);
    double s = py_mod(r * (atan2(sign * dx, -sign * dy) - c->path[1]), lap);
    if (s >= lap) s = s - lap;
    if (have_hint) s = s + lap * nearbyint((hint - s) / lap);
    frame(c, s, f);
    out[0] = s;
    out[1] = eps;
    out[2] = f[2];
    out[3] = f[3];
    return 0;
  }
  if (have_hint) {
    double s = hint, tol = NEWTON_TOL * (1.0 + fabs(px) + fabs(py));
    for (int it = 0; it < NEWTON_MAX_ITER; it++) {
      frame(c, s, f);
      double dx = px - f[0], dy = py - f[1];
      double cs = cos(f[2]), sn = sin(f[2]);
      double along = dx * cs + dy * sn, eps = dy * cs - dx * sn;
      if (fabs(along) <= tol) {
        out[0] = s;
        out[1] = eps;
        out[2] = f[2];
        out[3] = f[3];
        return 0;
      }
      s += along / py_max(1.0 - f[3] * eps, MIN_DENOMINATOR);
    }
  }
  double g[3];
  if (c->global_project(px, py, g)) return 1;
  frame(c, g[0], f);
  out[0] = g[0];
  out[1] = g[1];
  out[2] = g[2];
  out[3] = f[3];
  return 0;
}

// ------------------------------------------------------------------------ the law

// read_state (with unwrapping against the previous state), P' (12), the projection, u = -K y.
// The hint is the last s extrapolated in time with the last two evaluations.
static int evaluate(ucm_ctx* c, const double* qp, const double* qv, double t) {
  double R = c->radius;
  double w = qp[3], qx = qp[4], qy = qp[5], qz = qp[6];
  double n2 = w * w + qx * qx + qy * qy + qz * qz;
  double y2x = 2 * (qx * qy - w * qz) / n2;
  double y2y = 1 - 2 * (qx * qx + qz * qz) / n2;
  double y2z = 2 * (qy * qz + w * qx) / n2;
  double r20 = 2 * (qx * qz - w * qy) / n2, r22 = 1 - 2 * (qx * qx + qy * qy) / n2;
  double psi = atan2(-y2x, y2y), tilt = atan2(y2z, sqrt(y2x * y2x + y2y * y2y));
  double phi = atan2(-r20, r22);
  if (c->have_x) {
    psi = unwrap(psi, c->x[6]);
    phi = unwrap(phi, c->x[7]);
  }
  double cf = cos(phi), sf = sin(phi);
  double ox = qv[3], oy = qv[4], oz = qv[5];
  double w1 = cf * ox + sf * oz;
  double* x = c->x;
  x[0] = w1;
  x[1] = oy;
  x[2] = cf * oz - sf * ox;
  x[3] = qv[6] - w1 * R;
  x[4] = tilt;
  x[5] = qp[7];
  x[6] = psi;
  x[7] = phi;
  x[8] = qp[0];
  x[9] = qp[1];
  c->have_x = 1;

  double st = sin(tilt);
  c->xp = x[8] - R * st * sin(psi);
  c->yp = x[9] + R * st * cos(psi);

  double hint = 0.0;
  if (c->have_hint == 2) {
    hint = c->s1 + (t - c->t1) * (c->s1 - c->s0) / (c->t1 - c->t0);
  } else if (c->have_hint == 1) {
    hint = c->s1;
  }
  double out[4];
  if (locate(c, c->xp, c->yp, c->have_hint > 0, hint, out)) {
    c->error = 1;
    return 1;
  }
  // the history advances only with time (MuJoCo's reset after a warning sends it back):
  // the same rule as the Python loop, and t1 > t0 in the extrapolation
  if (c->have_hint == 0) {
    c->have_hint = 1;
    c->t1 = t;
  } else if (t > c->t1) {
    c->t0 = c->t1;
    c->s0 = c->s1;
    c->have_hint = 2;
    c->t1 = t;
  }
  c->s1 = out[0];
  c->q[0] = out[0];
  c->q[1] = out[1];
  c->q[2] = wrap_angle(psi - out[2]);
  c->kappa = out[3];
  const double* k = c->gains;
  c->u = -(k[0] * x[0] + k[1] * x[3] + k[2] * x[4] + k[3] * x[5] + k[4] * c->q[1] +
           k[5] * c->q[2]);
  return 0;
}

// ------------------------------------------------------------------------ the contact force

// unicycle_mj.sim.contact.ContactReader.reaction: the wheel-ground reaction (N, F_lon, F_lat)
// from the last forward computation in d. ids: the geoms wheel_contact and ground, the body
// wheel.
static void read_reaction(const mjModel* m, const mjData* d, int wheel_geom, int ground_geom,
                          int wheel_body, double* o) {
  // world_force: frame^T f summed over the wheel-ground contacts, signed for the wheel
  double total[3] = {0.0, 0.0, 0.0}, local[6];
  for (int i = 0; i < d->ncon; i++) {
    const mjContact* con = d->contact + i;
    int g0 = con->geom[0], g1 = con->geom[1];
    if (!((g0 == wheel_geom && g1 == ground_geom) || (g0 == ground_geom && g1 == wheel_geom)))
      continue;
    mj_contactForce(m, d, i, local);
    const mjtNum* fr = con->frame;
    for (int j = 0; j < 3; j++) {
      double w = fr[j] * local[0] + fr[3 + j] * local[1] + fr[6 + j] * local[2];
      total[j] += g1 == wheel_geom ? w : -w;
    }
  }
  // reaction: the wheel frame's x1 = y2 x e_z / |..| and y1 = e_z x x1 (y2 the axle)
  const mjtNum* xm = d->xmat + 9 * (size_t)wheel_body;
  double y2x = xm[1], y2y = xm[4];
  double x1x = y2y, x1y = -y2x;
  double norm = sqrt(x1x * x1x + x1y * x1y);
  x1x /= norm;
  x1y /= norm;
  double y1x = -x1y, y1y = x1x;
  o[0] = total[2];
  o[1] = total[0] * x1x + total[1] * x1y + total[2] * 0.0;
  o[2] = total[0] * y1x + total[1] * y1y + total[2] * 0.0;
}

// mj_step (engine_forward.c) split after its mj_forward, where d holds the forward computation
// at the state the step starts from (with the control in force there): the contact force is
// read into reaction (NaN if mj_checkPos or mj_checkVel rejected the state) when reaction is
// not NULL. The same calls as mj_step, so the same bits (tests/test_compiled.py checks it for
// every integrator the settings allow).
static void split_step(const mjModel* m, mjData* d, const int* ids, double* reaction) {
  int bad = d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number;
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  mj_forward(m, d);
  if (reaction) {
    if (d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number != bad) {
      reaction[0] = reaction[1] = reaction[2] = NAN;
    } else {
      read_reaction(m, d, ids[0], ids[1], ids[2], reaction);
    }
  }
  mj_checkAcc(m, d);
  if (mjENABLED(mjENBL_FWDINV)) mj_compareFwdInv(m, d);
  switch (m->opt.integrator) {
    case mjINT_EULER:
      mj_Euler(m, d);
      break;
    case mjINT_RK4:
      mj_RungeKutta(m, d, 4);
      break;
    case mjINT_IMPLICIT:
    case mjINT_IMPLICITFAST:
      mj_implicit(m, d);
      break;
    default:  // not split (no other integrator in MujocoSettings): the step from the start
      mj_step(m, d);
  }
}

// ------------------------------------------------------------------------ the loop

static _Thread_local ucm_ctx* active;  // the run this thread is stepping, if any

// mjcb_control for every run of the process: the continuous-mode law of this thread's run, on
// that run's mjData; nothing for a held run, another thread's, or any other mj_step.
void ucm_control(const mjModel* m, mjData* d) {
  (void)m;
  ucm_ctx* c = active;
  if (!c || d != c->d || c->mode != UCM_CONTINUOUS) return;
  if (c->cached) {  // the first stage of a step from a recorded sample: already evaluated
    c->cached = 0;
  } else if (c->error || evaluate(c, d->qpos, d->qvel, d->time)) {
    return;  // leave ctrl as it is; the chunk stops after this step
  }
  d->ctrl[c->actuator] = c->u;
}

static int warned(const mjData* d) {
  for (int i = 0; i < mjNWARNING; i++) {
    if (d->warning[i].number > 0) return 1;
  }
  return 0;
}

// mju_user_warning while runs step: the warnings are counted in d->warning and reported by the
// caller instead of printed
void ucm_quiet(const char* msg) { (void)msg; }

// Record the current state as row c->row (evaluating the law there when due).
static int record(ucm_ctx* c) {
  const mjModel* m = c->m;
  mjData* d = c->d;
  int due = c->mode == UCM_CONTINUOUS || c->step % c->hold_steps == 0;
  double u_held = c->u;
  if (evaluate(c, d->qpos, d->qvel, d->time)) return UCM_CALLBACK_ERROR;
  if (!due) c->u = u_held;  // the recorded force is the applied one
  c->cached = 1;  // the first stage (continuous) or step (held) from here reuses it
  double* r = c->rec + (size_t)c->row * N_ROW;
  memcpy(r, c->x, N_X * sizeof(double));
  memcpy(r + N_X, c->q, N_Q * sizeof(double));
  r[N_X + N_Q] = c->u;
  r[N_X + N_Q + 1] = c->xp;
  r[N_X + N_Q + 2] = c->yp;
  memcpy(c->rec_qpos + (size_t)c->row * m->nq, d->qpos, m->nq * sizeof(double));
  memcpy(c->rec_qvel + (size_t)c->row * m->nv, d->qvel, m->nv * sizeof(double));
  double margin = 1.0 - c->kappa * c->q[1];
  c->rec_margin[c->row] = margin;
  c->row++;
  // what simulate._check tests, so that it builds its report only where one is due
  int flagged = margin <= c->frame_margin || fabs(c->x[4]) >= c->tilt_limit ||
                fabs(c->x[5]) >= c->slider_limit || warned(d);
  for (int i = 0; i < N_X + N_Q && !flagged; i++) flagged = !isfinite(r[i]);
  return flagged ? UCM_FLAGGED : UCM_OK;
}

// Run n_steps MuJoCo steps under the law, then record the next sample (n_steps = 0: only
// record). Returns UCM_OK, UCM_FLAGGED (recorded, and the sample needs simulate._check: not
// finite, off the path frame, fallen, the slider at the axle's end or MuJoCo warned), UCM_WARNING (MuJoCo warned in the step
// from pre_time; nothing recorded) or UCM_CALLBACK_ERROR (the Python global projection failed).
int ucm_advance(ucm_ctx* c, int n_steps) {
  const mjModel* m = c->m;
  mjData* d = c->d;
  int rc = UCM_OK;
  if (c->row >= c->n_rows) return UCM_CALLBACK_ERROR;
  ucm_ctx* previous_active = active;
  active = c;
  for (int j = 0; j < n_steps; j++) {
    if (c->mode == UCM_HELD && c->step % c->hold_steps == 0 && !c->cached) {
      if (evaluate(c, d->qpos, d->qvel, d->time)) {
        rc = UCM_CALLBACK_ERROR;
        break;
      }
    }
    c->cached = c->mode == UCM_CONTINUOUS ? c->cached : 0;
    memcpy(c->pre_qpos, d->qpos, 8 * sizeof(double));
    memcpy(c->pre_qvel, d->qvel, 7 * sizeof(double));
    c->pre_time = d->time;
    if (c->mode == UCM_HELD) d->ctrl[c->actuator] = c->u;
    if (c->n_reactions < c->row) {
      // the first step from a sample: its mj_forward is the sample's, read its contact force
      split_step(m, d, c->contact_ids, c->rec_reaction + 3 * (size_t)(c->row - 1));
      c->n_reactions = c->row;
    } else {
      mj_step(m, d);
    }
    c->step++;
    if (c->error) {
      rc = UCM_CALLBACK_ERROR;
      break;
    }
    if (warned(d)) {
      rc = UCM_WARNING;
      break;
    }
  }
  active = previous_active;
  if (rc == UCM_OK) rc = record(c);
  return rc;
}

// ucm_advance up to max_rows times, stopping after the first call that does not return
// UCM_OK; *done: the calls made. Python calls it once for a stretch of samples that need no
// report, so a run takes the GIL back once a stretch, not once a sample (beside a thread
// that holds the GIL, each taking waits up to its switch interval).
int ucm_advance_rows(ucm_ctx* c, int n_steps, int max_rows, int* done) {
  int rc = UCM_OK;
  int k = 0;
  while (k < max_rows) {
    rc = ucm_advance(c, n_steps);
    k++;
    if (rc != UCM_OK) break;
  }
  *done = k;
  return rc;
}

// The contact force at the last recorded sample if no step has read it (the run's end):
// mj_forward there, with the control callback of the run (the sample's cached evaluation).
void ucm_finish(ucm_ctx* c) {
  if (c->row == 0 || c->n_reactions >= c->row) return;
  const mjModel* m = c->m;
  mjData* d = c->d;
  ucm_ctx* previous_active = active;
  active = c;
  if (c->mode == UCM_HELD) d->ctrl[c->actuator] = c->u;
  mj_forward(m, d);
  const int* ids = c->contact_ids;
  read_reaction(m, d, ids[0], ids[1], ids[2], c->rec_reaction + 3 * (size_t)(c->row - 1));
  c->n_reactions = c->row;
  active = previous_active;
}

// The Python loop's observation (a controller called from Python): evaluate()'s state map, P'
// (12) and projection at d's state and time t, the hint's history advanced, u left as it was.
// out: x (10), (s, eps, theta), x_P', y_P', kappa(s). Returns UCM_OK or UCM_CALLBACK_ERROR.
int ucm_observe(ucm_ctx* c, double t, double* out) {
  double u = c->u;
  if (evaluate(c, c->d->qpos, c->d->qvel, t)) return UCM_CALLBACK_ERROR;
  c->u = u;
  memcpy(out, c->x, N_X * sizeof(double));
  memcpy(out + N_X, c->q, N_Q * sizeof(double));
  out[N_X + N_Q] = c->xp;
  out[N_X + N_Q + 1] = c->yp;
  out[N_X + N_Q + 2] = c->kappa;
  return UCM_OK;
}

// ------------------------------------------------------------------------ test hooks

// One mj_step as split_step runs it (reaction: NULL, or 3 values read after its mj_forward).
void ucm_split_step(const mjModel* m, mjData* d, int wheel_geom, int ground_geom,
                    int wheel_body, double* reaction) {
  int ids[3] = {wheel_geom, ground_geom, wheel_body};
  split_step(m, d, ids, reaction);
}

void ucm_frame(const ucm_ctx* c, double s, double* out) { frame(c, s, out); }

int ucm_locate(ucm_ctx* c, double px, double py, int have_hint, double hint, double* out) {
  return locate(c, px, py, have_hint, hint, out);
}
