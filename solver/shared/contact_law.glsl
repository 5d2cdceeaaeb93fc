// Contact law, wall geometry and rigid-body kinematics: the ONE source of these
// formulas for both backends. This file is valid C++ (included inside
// sp::Law<Real>, see solver/contact_law.h) and valid GLSL 4.30 (prepended to
// every compute shader by gpu/shader_source.cpp). Keep it in the common subset:
// no references, no templates, no swizzles, no constructors of structs,
// literals wrapped in real(...). SP_FN / SP_CONST are defined by the includer.
//
// Sign conventions (design.md section 1): N points from sphere i to its
// partner j; normalVelocity = (v_j - v_i) . N is negative while approaching;
// f_n = k_beta xi^beta - k_alpha xi^alpha normalVelocity, force on i is
// -f_n N + F_t, with F_t dragging i along with j's motion at the contact.

// Sub-model codes (scene.contact.tangential / .rolling), the same on both sides.
SP_CONST int kTangentialNone = 0;
SP_CONST int kTangentialRegularisedCoulomb = 1;  // the paper's min(mu f_n, k_t |V|), no history
SP_CONST int kTangentialMindlin = 2;             // Hertz-Mindlin no-slip spring with history
SP_CONST int kTangentialLinearSpring = 3;        // Cundall-Strack spring with history
SP_CONST int kRollingNone = 0;
SP_CONST int kRollingConstantTorque = 1;         // mu_r R* f_n against the rolling spin
SP_CONST int kRollingEpsd = 2;                   // elastic-plastic spring-dashpot with history (Ai et al. 2011)

// Coefficients of one material pair, resolved on the host (ContactModel).
// All members are 4-byte scalars so the struct has the same layout in a
// std430 buffer and in a C++ array of PairLaw<float>.
struct PairLaw {
  real elasticStiffness;      // k_beta [N m^-beta]: 4/3 E* sqrt(R*) for Hertz
  real elasticExponent;       // beta: 1.5 Hertz, 1 linear
  real dampingCoefficient;    // k_alpha [N s m^-(1+alpha)] at referenceReducedMass
  real dampingExponent;       // alpha: 0.5 Kuwabara-Kono, 0.25 Tsuji, 0 linear dashpot
  real dampingMassExponent;   // k_alpha scales as (m_eff / m_ref)^this: 1 paper, 0.5 restitution
  real referenceReducedMass;  // m_ref [kg]
  real friction;              // mu [-]
  real tangentialViscosity;   // k_t [N s m^-1] of the regularised Coulomb law
  int clampAttraction;        // 1: f_n >= 0 (no cohesion from damping)
  int tangentialModel;        // kTangential*
  real tangentialStiffness;   // mindlin: 8 G* sqrt(R*) [N m^-1.5] (k_t = this sqrt(overlap)); linear-spring: k_t / k_n [-]
  real tangentialDampingRatio;  // eta_t: gamma_t = eta_t gamma_n sqrt(k_t / k_n) [-]
  int rollingModel;           // kRolling*
  real rollingFriction;       // mu_r [-]: the rolling torque is capped at mu_r R* f_n
  real effectiveRadius;       // R* [m] (1/R* = 1/R_i + 1/R_j; a wall has infinite radius)
  real rollingStiffnessFactor;  // epsd: k_r = this k_n [m^2] (2.25 mu_r^2 R*^2, Ai et al.)
  real rollingDampingRatio;   // epsd: C_r = this 2 sqrt(I_r k_r) [-]
  real rollingInertia;        // I_r [kg m^2]: reduced moment of inertia of the pair for the epsd dashpot
  real rollingRegularisation;  // constant-torque: below this rolling spin [rad/s] the torque is proportional to it
};

// Per-contact values are lanes: one contact in GLSL and in the scalar C++
// (lane = real, lmask = bool), several contacts at once in the SIMD pair
// kernel (solver/simd: lane = a batch of reals, lmask its comparison). The
// law's coefficients stay real, the same PairLaw for every lane. So a
// branch on the law is an `if`, and a branch on a contact's own values is
// ifElse(mask, then, otherwise): both sides are computed and each lane
// takes its own, with the same operations in the same order as the branch
// would run (the SIMD kernel is bit-identical to the scalar loop).

// What a contact keeps from one step to the next (design.md: the tangential
// spring zeta [m] and the epsd rolling spring torque [N m], both as seen from
// sphere i; the pair seen from j has both negated).
struct ContactHistory {
  lane3 spring;
  lane3 rollingSpring;
};

// The force and couple on i of one contact, and the history to keep.
struct ContactResult {
  lane3 force;        // on i, at the contact point
  lane3 couple;       // pure torque on i (rolling resistance); j gets -couple
  ContactHistory history;
  lane normalForce;   // f_n >= 0 [N] (for statistics)
};

SP_FN bool lawHasHistory(PairLaw law) {
  return law.tangentialModel == kTangentialMindlin || law.tangentialModel == kTangentialLinearSpring ||
         law.rollingModel == kRollingEpsd;
}

// x^e for the exponents that matter, without pow() in the common cases;
// root = sqrt(x), computed once per contact and shared by every power of
// the overlap the law needs (Hertz, Kuwabara-Kono, Mindlin, the stiffness).
SP_FN lane powerOfWithRoot(lane x, lane root, real e) {
  if (e == real(1.5)) return x * root;
  if (e == real(0.5)) return root;
  if (e == real(1.0)) return x;
  if (e == real(0.25)) return sqrt(root);
  if (e == real(0.0)) return lane(1.0);
  return pow(x, lane(e));
}
// powerOf, normalStiffness, tangentialStiffnessAt: one value (lane = real
// only), for dampingFor and the host's checks.
SP_FN real powerOf(real x, real e) {
  return powerOfWithRoot(x, sqrt(x), e);
}

// Damping coefficient for a contact between bodies of reduced mass m_eff.
SP_FN real dampingFor(PairLaw law, real reducedMass) {
  // Equal masses (up to the rounding of m_i m_j / (m_i + m_j)) need no pow().
  if (law.dampingMassExponent == real(0.0) || abs(reducedMass - law.referenceReducedMass) <= real(1e-6) * law.referenceReducedMass)
    return law.dampingCoefficient;
  real ratio = reducedMass / law.referenceReducedMass;
  return law.dampingCoefficient * powerOf(ratio, law.dampingMassExponent);
}

// Normal force magnitude (positive = repulsive), given the normal dashpot
// gamma_n = k_alpha overlap^alpha.
SP_FN lane normalForceWithDashpot(PairLaw law, lane overlap, lane overlapRoot, lane normalDashpot, lane normalVelocity) {
  lane elastic = law.elasticStiffness * powerOfWithRoot(overlap, overlapRoot, law.elasticExponent);
  lane damping = normalDashpot * normalVelocity;
  lane fn = elastic - damping;
  if (law.clampAttraction != 0) fn = max(fn, lane(0.0));
  return fn;
}
SP_FN lane normalForceMagnitude(PairLaw law, real dampingCoefficient, lane overlap, lane normalVelocity) {
  lane root = sqrt(overlap);
  lane dashpot = dampingCoefficient * powerOfWithRoot(overlap, root, law.dampingExponent);
  return normalForceWithDashpot(law, overlap, root, dashpot, normalVelocity);
}

// Regularised Coulomb friction on i: min(mu f_n, k_t |V|) along V, where V is
// the tangential velocity of j relative to i at the contact point.
SP_FN lane3 tangentialForce(PairLaw law, lane normalForce, lane3 slipVelocity) {
  if (law.tangentialModel != kTangentialRegularisedCoulomb) return lane3(lane(0.0));
  lane slip = length(slipVelocity);
  lane magnitude = min(law.friction * normalForce, law.tangentialViscosity * slip);
  return ifElse(slip > lane(0.0), slipVelocity * (magnitude / slip), lane3(lane(0.0)));
}

// Total contact force on i, given the unit normal N (i -> partner), the
// overlap and the partner's velocity relative to i at the contact point
// (the history-free laws: regularised Coulomb or frictionless).
SP_FN lane3 contactForce(PairLaw law, real dampingCoefficient, lane3 normal, lane overlap, lane3 relativeVelocity) {
  lane normalVelocity = dot(relativeVelocity, normal);
  lane fn = normalForceMagnitude(law, dampingCoefficient, overlap, normalVelocity);
  lane3 slip = relativeVelocity - normal * normalVelocity;
  return tangentialForce(law, fn, slip) - normal * fn;
}

// Normal contact stiffness dF_n/d(overlap) [N/m]: beta k_beta overlap^(beta-1).
SP_FN lane normalStiffnessWithRoot(PairLaw law, lane overlap, lane overlapRoot) {
  return law.elasticExponent * law.elasticStiffness * powerOfWithRoot(overlap, overlapRoot, law.elasticExponent - real(1.0));
}
SP_FN real normalStiffness(PairLaw law, real overlap) {
  return normalStiffnessWithRoot(law, overlap, sqrt(overlap));
}

// Tangential spring stiffness k_t [N/m] of the history models.
SP_FN lane tangentialStiffnessWithRoot(PairLaw law, lane overlap, lane overlapRoot) {
  if (law.tangentialModel == kTangentialMindlin) return law.tangentialStiffness * overlapRoot;
  return law.tangentialStiffness * normalStiffnessWithRoot(law, overlap, overlapRoot);
}
SP_FN real tangentialStiffnessAt(PairLaw law, real overlap) {
  return tangentialStiffnessWithRoot(law, overlap, sqrt(overlap));
}

// The geometry of a contact, the same for a pair of spheres and for a
// sphere against a wall: it acts on the normal N (from sphere i, centre xi,
// radius ri, towards the partner), halfway into the overlap, and each body's
// velocity is taken there (pointVelocity: a rigid body moving at v, spinning
// at w about its centre). Every pair and wall stage, scalar, batched and on
// the GPU, takes the contact point and the relative velocity from these.
SP_FN lane3 contactPoint(lane3 xi, lane ri, lane3 normal, lane overlap) {
  return xi + normal * (ri - real(0.5) * overlap);
}
SP_FN lane3 pointVelocity(lane3 v, lane3 w, lane3 centre, lane3 point) {
  return v + cross(w, point - centre);
}

// A history vector carried into the current tangent plane: its component
// along N is removed and its length kept (the contact frame has turned).
// A zero vector stays zero; one along N (no tangent part left) is dropped.
SP_FN lane3 rotateIntoTangentPlane(lane3 v, lane3 normal) {
  lane len2 = dot(v, v);
  lane3 t = v - normal * dot(v, normal);
  lane tlen2 = dot(t, t);
  lane3 turned = ifElse(tlen2 > lane(0.0), t * sqrt(len2 / tlen2), lane3(lane(0.0)));
  return ifElse(len2 > lane(0.0), turned, v);
}

// Tangential spring with history (mindlin, linear-spring): zeta is carried
// into the tangent plane, advanced by V dt, F = k_t zeta + gamma_t V drags i
// along with j; beyond mu f_n the force is capped and the spring set to
// what that force implies (it slips; LAMMPS's convention).
// gamma_t = eta_t gamma_n sqrt(k_t / k_n): the same damping ratio as the
// normal direction (gamma_n = k_alpha overlap^alpha is the normal dashpot).
SP_FN ContactResult tangentialSpringStep(PairLaw law, lane fn, lane normalDashpot, lane overlap, lane overlapRoot, lane3 normal,
                                         lane3 slip, lane3 spring, real dt) {
  ContactResult r;
  r.couple = lane3(lane(0.0));
  r.history.rollingSpring = lane3(lane(0.0));
  r.normalForce = fn;
  lane kt = tangentialStiffnessWithRoot(law, overlap, overlapRoot);
  lane kn = normalStiffnessWithRoot(law, overlap, overlapRoot);
  lane gammaT = ifElse(kn > lane(0.0), law.tangentialDampingRatio * normalDashpot * sqrt(kt / kn), lane(0.0));
  lane3 zeta = rotateIntoTangentPlane(spring, normal) + slip * lane(dt);
  lane3 F = zeta * kt + slip * gammaT;
  lane limit = law.friction * fn;
  lane F2 = dot(F, F);
  lmask sliding = F2 > limit * limit;
  lane3 capped = F * (limit / sqrt(F2));
  lane3 slidSpring = ifElse(kt > lane(0.0), (capped - slip * gammaT) * (lane(1.0) / kt), lane3(lane(0.0)));
  r.force = ifElse(sliding, capped, F);
  r.history.spring = ifElse(sliding, slidSpring, zeta);
  return r;
}

// Rolling resistance: a couple on i against the relative rolling spin
// omega_r = (omega_i - omega_j) minus its N part. constant-torque: mu_r R* f_n
// (proportional below rollingRegularisation, so a resting grain does not
// flip the torque every step); epsd: a rolling spring k_r = 2.25 mu_r^2 R*^2 k_n
// with history, capped at mu_r R* f_n, and a dashpot while it is elastic.
struct RollingResult {
  lane3 couple;  // on i
  lane3 spring;  // epsd spring torque to keep [N m]
};
SP_FN RollingResult rollingCouple(PairLaw law, lane fn, lane overlap, lane overlapRoot, lane3 normal, lane3 relativeSpin,
                                  lane3 spring, real dt) {
  RollingResult r;
  r.couple = lane3(lane(0.0));
  r.spring = lane3(lane(0.0));
  if (law.rollingModel != kRollingConstantTorque && law.rollingModel != kRollingEpsd) return r;
  lane3 wr = relativeSpin - normal * dot(relativeSpin, normal);
  lane limit = law.rollingFriction * law.effectiveRadius * fn;
  if (law.rollingModel == kRollingConstantTorque) {
    lane w = length(wr);
    r.couple = ifElse(w > lane(0.0), wr * (-limit / max(w, lane(law.rollingRegularisation))), lane3(lane(0.0)));
    return r;
  }
  lane kr = law.rollingStiffnessFactor * normalStiffnessWithRoot(law, overlap, overlapRoot);
  lane3 M = rotateIntoTangentPlane(spring, normal) - wr * (kr * lane(dt));
  lane M2 = dot(M, M);
  lmask mobilised = M2 > limit * limit;
  lane3 capped = M * (limit / sqrt(M2));
  lane damper = law.rollingDampingRatio * real(2.0) * sqrt(law.rollingInertia * kr);
  r.spring = ifElse(mobilised, capped, M);
  r.couple = ifElse(mobilised, capped, M - wr * damper);  // fully mobilised: no dashpot (Ai et al. 2011, model C)
  return r;
}

// One contact of any sub-model combination: normal force, tangential force
// and rolling couple on i, and the history to keep. relativeVelocity is j's
// velocity relative to i at the contact point, relativeSpin omega_i - omega_j.
SP_FN ContactResult contactWithHistory(PairLaw law, real dampingCoefficient, lane3 normal, lane overlap, lane3 relativeVelocity,
                                       lane3 relativeSpin, ContactHistory history, real dt) {
  lane normalVelocity = dot(relativeVelocity, normal);
  lane root = sqrt(overlap);
  lane normalDashpot = dampingCoefficient * powerOfWithRoot(overlap, root, law.dampingExponent);
  lane fn = normalForceWithDashpot(law, overlap, root, normalDashpot, normalVelocity);
  lane3 slip = relativeVelocity - normal * normalVelocity;
  ContactResult r;
  if (law.tangentialModel == kTangentialMindlin || law.tangentialModel == kTangentialLinearSpring) {
    r = tangentialSpringStep(law, fn, normalDashpot, overlap, root, normal, slip, history.spring, dt);
  } else {
    r.force = tangentialForce(law, fn, slip);
    r.history.spring = lane3(lane(0.0));
  }
  r.force = r.force - normal * fn;
  r.normalForce = fn;
  RollingResult rolling = rollingCouple(law, fn, overlap, root, normal, relativeSpin, history.rollingSpring, dt);
  r.couple = rolling.couple;
  r.history.rollingSpring = rolling.spring;
  return r;
}

// ---- Rigid-body kinematics --------------------------------------------------
// Quaternions are (x, y, z, w) with w the scalar part; they rotate body -> world.
SP_FN real3 rotateVector(real4 q, real3 v) {
  real3 u = real3(q.x, q.y, q.z);
  real3 t = cross(u, v) * real(2.0);
  return v + t * q.w + cross(u, t);
}
SP_FN real3 rotateVectorInverse(real4 q, real3 v) {
  real4 conj = real4(-q.x, -q.y, -q.z, q.w);
  return rotateVector(conj, v);
}
// (on lanes: the batched kick runs it on several grains at once)
SP_FN lane4 quaternionProduct(lane4 a, lane4 b) {
  lane3 av = lane3(a.x, a.y, a.z);
  lane3 bv = lane3(b.x, b.y, b.z);
  lane3 v = bv * a.w + av * b.w + cross(av, bv);
  return lane4(v.x, v.y, v.z, a.w * b.w - dot(av, bv));
}
// q / |q| for a quaternion that is a unit one but for round-off (|q|^2 =
// 1 + e, |e| < 1e-6): one Newton step of 1/sqrt(|q|^2) from 1, whose error
// 3 e^2 / 8 is below the working precision's round-off for the e a product
// of unit quaternions leaves (a few ulp), without the square root and the
// division of normalize(); any other q gets normalize().
SP_FN lane4 renormaliseNearUnit(lane4 q, lane norm2) {
  return q * (real(1.5) - real(0.5) * norm2);
}
SP_FN real4 renormalise(real4 q) {
  real norm2 = dot(q, q);
  if (abs(norm2 - real(1.0)) < real(1e-6)) return renormaliseNearUnit(q, norm2);
  return normalize(q);
}

// The rotation increment dq = (w sin(x) / |w|, cos(x)) from x^2 (the half
// angle's square) by the Taylor series to the x^7 / x^8 terms, for x below
// 0.05 rad: there the first term left out is under 1e-16 relative, and
// sin/cos cost a tenth of a step. The coefficients are reciprocals in the
// working precision (folded at compile time), so the series has no division.
SP_FN lane4 orientationIncrementSeries(lane3 angularVelocity, lane x2, real halfDt) {
  lane sinOverRate = halfDt * (real(1.0) - x2 * (real(1.0) / real(6.0)) * (real(1.0) - x2 * (real(1.0) / real(20.0)) * (real(1.0) - x2 * (real(1.0) / real(42.0)))));
  lane c = real(1.0) - x2 * real(0.5) * (real(1.0) - x2 * (real(1.0) / real(12.0)) * (real(1.0) - x2 * (real(1.0) / real(30.0)) * (real(1.0) - x2 * (real(1.0) / real(56.0)))));
  return lane4(angularVelocity.x * sinOverRate, angularVelocity.y * sinOverRate, angularVelocity.z * sinOverRate, c);
}

// Exact rotation by the world-frame angular velocity over dt (exponential
// map), renormalised so round-off never accumulates into a scale.
// dq = (axis sin(x), cos(x)) with half angle x = |w| dt / 2 and axis w / |w|,
// so its vector part is w (sin(x) / |w|) = w (dt / 2) (sin(x) / x): below
// 0.05 rad the series of sin(x) / x and cos(x) in x^2 = |w|^2 (dt / 2)^2 needs
// neither the square root of |w| nor a division (they were a chain of two
// long-latency operations per grain, each grain's kick-and-drift waiting on
// them).
SP_FN real4 integrateOrientation(real4 q, real3 angularVelocity, real dt) {
  real halfDt = real(0.5) * dt;
  real x2 = dot(angularVelocity, angularVelocity) * (halfDt * halfDt);  // (half angle)^2
  if (!(x2 > real(1e-24))) return renormalise(q);  // half angle 1e-12 rad or less: no turn
  if (x2 < real(0.0025)) return renormalise(quaternionProduct(orientationIncrementSeries(angularVelocity, x2, halfDt), q));
  real rate = length(angularVelocity);
  real halfAngle = halfDt * rate;
  real sinOverRate = sin(halfAngle) * (real(1.0) / rate);  // sin(x) / |w|
  real4 dq = real4(angularVelocity.x * sinOverRate, angularVelocity.y * sinOverRate, angularVelocity.z * sinOverRate, cos(halfAngle));
  return renormalise(quaternionProduct(dq, q));
}
// omega = R I_body^-1 R^T L, with the body frame on the principal axes.
// A body with equal principal moments (a sphere, a regular tetrahedral
// clump) needs no rotation: omega = L / I in any frame.
SP_FN real3 angularVelocityFromMomentum(real4 q, real3 inverseInertiaBody, real3 angularMomentum) {
  if (inverseInertiaBody.x == inverseInertiaBody.y && inverseInertiaBody.y == inverseInertiaBody.z)
    return angularMomentum * inverseInertiaBody.x;
  real3 lb = rotateVectorInverse(q, angularMomentum);
  real3 wb = real3(lb.x * inverseInertiaBody.x, lb.y * inverseInertiaBody.y, lb.z * inverseInertiaBody.z);
  return rotateVector(q, wb);
}

// ---- Neighbour grid -----------------------------------------------------------
// Spheres are counting-sorted into buckets of a hashed uniform grid (Green,
// "Particle simulation using CUDA"). A row of cells along x maps to
// consecutive buckets (row hash + ix), so the three cells ix-1..ix+1 of a
// neighbourhood are one contiguous run of the sorted array. The key tells
// cells that share a bucket apart; it wraps every 1024 cells, which only adds
// candidates that the distance test then rejects.
SP_FN uint hashRow(int iy, int iz) {
  return (uint(iy) * 19349663u) ^ (uint(iz) * 83492791u);
}
SP_FN uint hashCell(int ix, int iy, int iz) {
  return hashRow(iy, iz) + uint(ix);
}
SP_FN uint cellKey(int ix, int iy, int iz) {
  return (uint(ix) & 1023u) | ((uint(iy) & 1023u) << 10) | ((uint(iz) & 1023u) << 20);
}
// True when key is one of the cells (cx-1..cx+1, cy, cz) given by rowKey =
// cellKey(0, cy, cz) and cx.
SP_FN bool keyInRun(uint key, uint rowKey, int cx) {
  return (key & ~1023u) == rowKey && (((key & 1023u) - (uint(cx - 1) & 1023u)) & 1023u) <= 2u;
}

// ---- Analytic walls ------------------------------------------------------------
// A wall hit: unit normal from the wall into the sphere, and the overlap.
struct WallHit {
  real3 normal;
  real overlap;
};

SP_FN WallHit noWallHit() {
  WallHit h;
  h.normal = real3(real(0.0), real(0.0), real(1.0));
  h.overlap = real(0.0);
  return h;
}

// Floor: the half-space z < 0.
SP_FN WallHit floorContact(real3 p, real radius) {
  WallHit h;
  h.normal = real3(real(0.0), real(0.0), real(1.0));
  h.overlap = radius - p.z;
  return h;
}

// A bounded floor (scene.plate): the disc z = 0, rho <= radius around
// (centreX, centreY), whose rim is a sharp circular edge. Over the disc it
// is the floor; beyond the rim the contact is with the edge, along the line
// from the nearest rim point to the centre, so a grain rolls over it and
// falls. The disc has no thickness and is solid from above only.
struct PlateShape {
  real centreX;  // [m]
  real centreY;
  real radius;   // [m]
  int pad0;
};

SP_FN WallHit plateContact(PlateShape plate, real3 p, real radius) {
  real dx = p.x - plate.centreX;
  real dy = p.y - plate.centreY;
  real rho = sqrt(dx * dx + dy * dy);
  // Over the disc: the floor, solid from above only (a centre below z = 0
  // there belongs to a grain that has already fallen past the rim).
  if (rho <= plate.radius) return p.z >= real(0.0) ? floorContact(p, radius) : noWallHit();
  // The rim point nearest the centre, and the line from it to the centre.
  real er = rho - plate.radius;
  real d = sqrt(er * er + p.z * p.z);
  WallHit h;
  h.overlap = radius - d;
  h.normal = d > real(0.0) ? real3(er * dx / (rho * d), er * dy / (rho * d), p.z / d) : real3(real(0.0), real(0.0), real(1.0));
  return h;
}

// Funnel: a conical shell (optionally continued by a cylinder) described in
// its meridional (r, z) plane by the centre line of the wall; the wall is
// that line thickened by halfThickness on each side, so the inner surface,
// the outer surface and the rounded rims all come from one distance.
struct FunnelShape {
  real centreX;        // axis position [m]
  real centreY;
  real lowerR;         // centre-line point at the outlet rim [m]
  real lowerZ;
  real upperR;         // centre-line point at the top of the cone [m]
  real upperZ;
  real topZ;           // top of the cylindrical section (== upperZ if none) [m]
  real halfThickness;  // half the wall thickness [m]
  int enabled;
  int pad0;
};

// Closest point to (r, z) on the segment a-b of the meridional plane.
SP_FN real3 closestOnSegment2(real r, real z, real ar, real az, real br, real bz) {
  real dr = br - ar;
  real dz = bz - az;
  real len2 = dr * dr + dz * dz;
  real t = len2 > real(0.0) ? ((r - ar) * dr + (z - az) * dz) / len2 : real(0.0);
  t = clamp(t, real(0.0), real(1.0));
  return real3(ar + t * dr, az + t * dz, real(0.0));
}

SP_FN WallHit funnelContact(FunnelShape f, real3 p, real radius) {
  if (f.enabled == 0) return noWallHit();
  real dx = p.x - f.centreX;
  real dy = p.y - f.centreY;
  real rho = sqrt(dx * dx + dy * dy);
  real3 radial = rho > real(0.0) ? real3(dx / rho, dy / rho, real(0.0)) : real3(real(1.0), real(0.0), real(0.0));
  real3 q = closestOnSegment2(rho, p.z, f.lowerR, f.lowerZ, f.upperR, f.upperZ);
  if (f.topZ > f.upperZ) {
    real3 qc = closestOnSegment2(rho, p.z, f.upperR, f.upperZ, f.upperR, f.topZ);
    real dc = (rho - qc.x) * (rho - qc.x) + (p.z - qc.y) * (p.z - qc.y);
    real d0 = (rho - q.x) * (rho - q.x) + (p.z - q.y) * (p.z - q.y);
    if (dc < d0) q = qc;
  }
  real er = rho - q.x;
  real ez = p.z - q.y;
  real dist = sqrt(er * er + ez * ez);
  WallHit h;
  h.overlap = radius + f.halfThickness - dist;
  if (dist > real(0.0)) {
    h.normal = radial * (er / dist) + real3(real(0.0), real(0.0), ez / dist);
  } else {
    h.normal = real3(real(0.0), real(0.0), real(1.0));
  }
  return h;
}

// Gate: a disc of radius gateRadius in the plane z = gateZ that holds the
// fill from below until it is opened. It pushes only spheres whose centre is
// above the plane, so a sphere already below it is never shot upwards.
SP_FN WallHit gateContact(real3 p, real radius, real centreX, real centreY, real gateZ, real gateRadius) {
  real dx = p.x - centreX;
  real dy = p.y - centreY;
  if (dx * dx + dy * dy > gateRadius * gateRadius || p.z < gateZ) return noWallHit();
  WallHit h;
  h.normal = real3(real(0.0), real(0.0), real(1.0));
  h.overlap = radius - (p.z - gateZ);
  return h;
}

// Energy bookkeeping (energy.csv's kinetic_flank): a pile grain counts for
// the flank when its centre lies outside the stream's impact zone, a vertical
// cylinder of radius impactRadius around the funnel axis (solver/fill.h,
// ImpactZone), and above the floor plane (below it, a grain has fallen past a
// bounded plate's rim and is no longer on the pile). Radius 0: every pile
// grain above z = 0 is on the flank.
SP_FN bool onTheFlank(real3 p, real centreX, real centreY, real impactRadius) {
  real dx = p.x - centreX;
  real dy = p.y - centreY;
  return dx * dx + dy * dy > impactRadius * impactRadius && p.z >= real(0.0);
}
