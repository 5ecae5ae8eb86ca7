// SPDX-License-Identifier: MIT
#pragma once
// A straw as a chain of nodes and segments (Yade's GridNode / GridConnection construction), with
// a twist degree of freedom per segment (as discrete elastic rods have, Bergou et al. 2008,
// "Discrete elastic rods", ACM TOG 27(3); Bergou et al. 2010, "Discrete viscous threads").
//
// Who owns what:
//   * Nodes own the mass and the translation. A straw of N segments has N + 1 nodes; each
//     segment's mass ML·l is split half-and-half onto its two end nodes, so interior nodes carry
//     ML·l and the two end nodes ML·l/2 (the consistent lumped mass of a beam: right total mass,
//     right centre of mass). Nodes are points: the rotation of a segment across its axis is that
//     of its chord, ω_chord = d × ḋ / |d|² (d = x_1 − x_0), and its inertia is the nodes'.
//   * Segments own the contact shape (a capsule of radius R around the axis node_i → node_i+1)
//     and the spin: each segment is a rigid tube about its own axis, with an angular velocity
//     ω_s about û = d/|d| (its "spin") and the spin inertia of the hollow tube
//     I_s = m_seg (R² + r_i²)/2, m_seg = ML·l, r_i = R − e. Every segment, end segments included,
//     has its whole I_s: for the spin a segment is one rigid body, while for translation its mass
//     sits on its two nodes, so the straw's spin inertia is M (R² + r_i²)/2 and its mass M, both
//     exact. The segment's angular velocity is ω = ω_chord + ω_s û. A segment's spin is stored at
//     its first node's index (a straw's last node holds 0), so the node field list carries it.
//   * Joints own the twist τ (below): one angle per interior node, and one at each end node for
//     a clamp, stored at the joint's node.
//   * Why this and not rotating nodes (Yade's GridNode carries an orientation): bending stays the
//     calibrated, tested angle spring between chords below (cantilever, 3-point bending and the
//     vibration mode against beam theory), and the one thing a chain of points lacks — the turn
//     of the tube about its own axis — is added as one scalar per segment (and its twist as one
//     per joint), as discrete elastic rods do. The rotation across the axis needs no new state:
//     it is the chord's.
//   * A contact force F on a segment at axis parameter t (point q = x_0 + t d), acting at the
//     surface point p = q + r (r = ±(R − δ/2) n, the radial lever: every contact normal on a
//     capsule passes through its axis), reaches the segment as
//       force     (1 − t) F on node i and t F on node i + 1 (the lever rule);
//       moment    M = r × F (plus a rolling reaction, below), split along the axis:
//                 M·û turns the spin, and the part across the axis M⟂ = M − (M·û) û becomes the
//                 node couple f_1 = (M⟂ × d)/|d|², f_0 = −f_1, whose moment is exactly M⟂ and
//                 whose power is M⟂·ω_chord.
//     The surface point moves at (1 − t) v_i + t v_i+1 + ω × r, so the power F·v_p is exactly
//     what force, couple and spin torque take: the contact is energy-consistent, and p × F in
//     all is what the straw's angular momentum Σ x × m v + Σ I_s ω_s û receives. The mass an
//     impulse at the point sees along the normal is 1/m = (1−t)²/m_i + t²/m_i+1 (the normal
//     passes through the axis, so spin and couple do not enter it); the contact law takes it as
//     m* for both dampers.
//   * Rolling resistance of a kernel on a segment (contact_law.hpp, rolling_torque) acts against
//     the kernel's rotation relative to the segment's ω = ω_chord + ω_s û, and its reaction −M_r
//     acts on the segment like the moment above (axial part to the spin, the rest as a couple),
//     so it turns the straw and keeps angular momentum.
//   * One contact per joint region (the joint rule, as Yade's sphere–GridConnection geometry):
//     near an interior joint a body touches the capsules of both segments, which overlap there.
//     A contact clamped to a segment's far end (t = 1) at an interior joint is left to the next
//     segment; one clamped to a segment's start (t = 0) is left to the previous segment when the
//     body projects onto that one before its end, so the segment the body projects into holds
//     it; where the body projects past the joint on both (the convex side of a bent joint) the
//     segment that starts there holds it; where it projects inside both (the concave side) both
//     hold theirs, two real contacts. Segment–segment contacts apply the rule on each side. So a
//     body near the joint of a straight straw feels the one capsule the chain's union is, and
//     as it crosses the joint the contact passes to the next segment at the same point with the
//     same overlap, taking its tangential (and rolling) history along (contact_pass.cpp).
//     Walls and bars hold a segment at its end nodes (contact_geometry.hpp, segment_plane_contact
//     and segment_bar_contacts), and an interior node's contact is the segment's that starts
//     there: a joint on a wall or a bar is pushed once, not twice.
//   * Neighbouring segments of one straw (sharing a node) never contact each other; segments
//     two or more apart can (a straw folding onto itself).
//
// Internal forces (DESIGN §2.1), l the rest length of a segment (total length / segments):
//   axial    per segment, F = k_e (|d| − l) + c_e (v_1 − v_0)·û along û = d/|d|,
//            k_e = E_e A / l,  c_e = 2 ζ √(k_e m/2)  (m the interior node mass)
//   bending  per interior node j (joint between segments j−1 and j), energy ½ k_b θ², θ the angle
//            between the two segment axes u1, u2, k_b = E_b I_b / l; forces are −∇ of the energy:
//              F_{j+1} =  k_b (θ/sinθ) (u1 − cosθ u2)/L2,  F_{j−1} = −k_b (θ/sinθ)(u2 − cosθ u1)/L1,
//              F_j = −(F_{j−1} + F_{j+1})      (θ/sinθ → 1 as θ → 0: no singularity when straight)
//            damping: a Rayleigh dissipation ½ c_b |d(u2 − u1)/dt|², smooth through θ = 0, with
//            c_b = ζ l √(k_b m), the damping ratio ζ of one joint's mode (middle node moving).
//   torsion  per interior joint, energy ½ k_t τ², k_t = G J / l, J = 2 I_b = π/2 (R⁴ − r_i⁴) (G =
//            shear_modulus_pa; 0 = no torsion, the spins are then free). τ is the discrete twist
//            of Bergou et al.: with a material director m_i ⟂ u_i on each segment, carried along
//            by the smallest rotation of its axis as the nodes move (parallel transport in time)
//            and turned about it by the spin, τ is the signed angle about u2 from P m1 to m2, P
//            the parallel transport taking u1 to u2. The directors themselves are not needed, only
//            how τ changes, and τ is what is stored (0 at the start: a straw starts untwisted):
//              dτ = dφ_j − dφ_{j−1} + ∂τ/∂x · dx,
//            dφ_i = ω_s,i dt the turn of segment i, and the bending's part with
//            ∂τ/∂x_{j−1} = −κb/(2 L1), ∂τ/∂x_{j+1} = κb/(2 L2), ∂τ/∂x_j = −(both),
//            κb = 2 u1 × u2/(1 + u1·u2) (Bergou et al. 2008 §4.2, the holonomy; checked against
//            transported directors by finite differences), taken at the drift's midpoint. The
//            spin torques are −k_t τ on segment j and +k_t τ on segment j−1; the nodes get
//            −k_t τ ∂τ/∂x (second order in τ·θ, small, but without it bending a twisted straw
//            changes its twist for nothing and angular momentum drifts). Damping: −c_t (ω_2 − ω_1)
//            on segment j and the reverse on j−1, c_t = ζ √(2 k_t I_s), the damping ratio ζ of
//            one segment's mode between two held neighbours (as for bending).
//            The torsion torques and their damping are not kicked like the other forces: after
//            the drift, advance_straw_spins takes the spins of each straw through them by the
//            implicit midpoint rule (a tridiagonal solve per straw; contact torques are kicked
//            around it as usual). Stiff torsion then sets no time step: explicitly, the top of
//            the spin chain, ω_t = 2 √(k_t/I_s), would need dt < 2/ω_t (√(1+2ζ²) − √2 ζ), which for
//            wheat straw (G = 400 MPa, R = 2 mm, e = 0.3 mm, ML = 0.4 g/m, l = 18.75 mm) is 7.6 µs
//            against the axial spring's 16.5 µs, and about twice the run time. The rule keeps
//            the springs' energy exactly for a frozen axis and runs the first torsional mode at
//            tan(ω dt/2) = ω_c dt/2 (0.2 % slow at ω_c dt = 0.16).
//            The contacts see the spin a segment turned with in the drift, Δφ/dt = (ω + ω')/2
//            (StrawStore::spin_rate), as they see the nodes' drift velocities: their tangential
//            springs then stretch by what the surface moved. Taking the spin after the solve, ω',
//            put the torsion's change of spin in that step into the springs ahead of the turn, a
//            phase lead that fed energy into every loaded bed: a frictional stack of crossed
//            straws without dampers gained energy (straw_stack_test) and a damped one 30 layers
//            deep never came to rest (issue 9's closing note, session 23).
//   gyro     per segment: the spin's angular momentum I_s ω_s û turns with the axis; the spin
//            torque pays for I_s ω̇_s û, and the rest, I_s ω_s u̇, is taken from the rotation across
//            the axis as the node couple of −I_s ω_s u̇ (⟂ ω_chord: it does no work). Without it
//            the straw's angular momentum Σ x × m v + Σ I_s ω_s û would not be kept.
//   clamp    a wall joint at an end node (Simulation::clamp_straw_end): the end node is fixed and
//            the angle between the end segment and the clamp direction has its own bending
//            spring of stiffness 2 k_b (a half-segment joint, as if a ghost node sat at −l), which
//            reproduces the clamped cantilever to 1 + 1/(2N²). The clamp holds the turn too: a
//            torsion spring 2 k_t (damping 2 c_t) on the twist between the end segment and the
//            clamp (0 when clamped; its κb from the clamp direction and the segment). A straw
//            clamped at one end and free at the other then has its first torsional mode at
//            ω = 2 √(k_t/I_s) sin(π/(4N)) (mode φ_i ∝ sin(π (i + ½)/(2N))), (π/(4N))/sin(π/(4N))
//            below the tube's (π/2L) √(G J/(ρ J)) (0.16 % at N = 8, 1.1 % at N = 3).
//
// Stability (critical_time_step_s): for the chain ω_max = max(2√(k_e/m), 4√(k_b/m)/l), the top of
// the spectra of the axial second difference and of the bending fourth difference; the
// velocity-Verlet limit with damping ratio ζ is dt = 2/ω_max · (√(1+ζ²) − ζ). Torsion adds none
// (above). The spin makes a tangential contact on a straw stiffer: at an end node (m_e =
// m_seg/2) the tangential point mass is 1/(1/m_e + R²/I_s) = 0.63 m_e (R = 2 mm, e = 0.3 mm), so
// the tangential mode of an end-node contact, S_t/S_n = 2(1 − ν)/(2 − ν) = 0.82 of the normal
// stiffness (ν = 0.3), runs at 1.14 times the normal one (without spin 0.91 times); with the
// tangential damper (γ_t from the normal m*, so a higher damping ratio) its critical step is 0.81
// of the normal impact step that the dt rule takes (config.hpp; straw–straw e = 0.3, 0.82 for
// straw–steel e = 0.4). The rule's safety factor 0.5 covers it (the step taken is at most 0.62
// of that mode's limit), as it covers a kernel's tangential–rotational mode (2/7 of its mass,
// 1.7 times its normal frequency).

#include "winnow/engine/config.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace winnow::engine {

/// Derived constants of one straw.
struct StrawModel {
  std::uint32_t first_node = 0;
  std::uint32_t node_count = 0;
  double radius_m = 0.0;
  double rest_length_m = 0.0;         ///< l
  double node_mass_kg = 0.0;          ///< interior node; end nodes carry half
  double axial_stiffness = 0.0;       ///< k_e [N/m]
  double axial_damping = 0.0;         ///< c_e [N s/m]
  double bending_stiffness = 0.0;     ///< k_b [N m/rad]
  double bending_damping = 0.0;       ///< c_b [N m s]
  double torsion_stiffness = 0.0;     ///< k_t = G J / l [N m/rad] (0: no torsion)
  double torsion_damping = 0.0;       ///< c_t [N m s]
  double spin_inertia = 0.0;          ///< I_s = m_seg (R² + r_i²)/2 of one segment [kg m²]
  bool clamped_start = false;         ///< wall joint at node 0
  bool clamped_end = false;           ///< wall joint at the last node
  Vec3 clamp_start_direction = Vec3::UnitX();  ///< unit axis the first segment is held to
  Vec3 clamp_end_direction = Vec3::UnitX();    ///< unit axis the last segment is held to
};

/// Second moment of area I_b = π/4 (R⁴ − (R−e)⁴) [m⁴] and wall area A = π (R² − (R−e)²) [m²].
[[nodiscard]] double straw_second_moment_m4(const StrawProperties& p);
[[nodiscard]] double straw_wall_area_m2(const StrawProperties& p);
/// Polar moment of area J = π/2 (R⁴ − (R−e)⁴) = 2 I_b [m⁴] (torsion of the tube).
[[nodiscard]] double straw_polar_moment_m4(const StrawProperties& p);
/// Spin inertia of a hollow tube of mass m about its axis, m (R² + (R−e)²)/2 [kg m²].
[[nodiscard]] double tube_spin_inertia_kg_m2(const StrawProperties& p, double mass_kg);


/// Builds the derived constants for a straw of `segments` segments of rest length l.
[[nodiscard]] StrawModel make_straw_model(const StrawProperties& p, double rest_length_m, std::uint32_t first_node,
                                          std::uint32_t node_count);

/// Largest stable velocity-Verlet step of the straw's internal springs (before any safety factor).
[[nodiscard]] double straw_critical_time_step_s(const StrawProperties& p, double rest_length_m);

/// One straw's state as the internal forces read it: node_count entries each, the per-segment
/// ones (spin) at the segment's first node (the last entry unused), the per-joint twist at the
/// joint's node (node 0 and the last node: the clamps' joints).
struct StrawState {
  const Vec3* x;       ///< node positions
  const Vec3* v;       ///< node velocities
  const double* spin;  ///< spins ω_s [rad/s]
  const double* twist; ///< twists τ [rad], as advance_straw_spins left them
};

/// Adds the axial, bending, torsion and clamp forces of one straw, and the spins' gyroscopic
/// couple, to the node forces f (node_count entries). The torsion springs' torques on the spins
/// are not forces of the step: advance_straw_spins integrates them.
void add_straw_internal_forces(const StrawModel& s, const StrawState& state, Vec3* f);

/// The spin state of one straw that advance_straw_spins updates (node_count entries each: per
/// segment at its first node, per joint at its node, as in StrawState).
struct StrawSpinState {
  const Vec3* x;  ///< node positions after the drift
  const Vec3* v;  ///< the velocities the nodes drifted with
  double* spin;   ///< ω_s [rad/s]
  double* twist;  ///< τ of each joint [rad]
  double* rate;   ///< out: the spin each segment turned with over dt, Δφ/dt [rad/s]
};

/// After the nodes have drifted to x with v over dt: adds the twist the motion gave each joint,
/// and takes the spins through the torsion springs over dt (implicit midpoint, so torsion sets
/// no time step) with the twist they turn; `rate` gets each segment's turn over dt (the mean of
/// its spin before and after; the spin itself without torsion). `scratch`: work space.
void advance_straw_spins(const StrawModel& s, const StrawSpinState& state, double dt, std::vector<double>& scratch);

/// Elastic energy stored in one straw's axial, bending and torsion springs [J] (twist: its joints'
/// twists, node_count entries).
[[nodiscard]] double straw_internal_energy_j(const StrawModel& s, const Vec3* x, const double* twist);

}  // namespace winnow::engine
