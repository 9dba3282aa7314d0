"""Models of PyDy's documentation examples, derived as the examples derive them.

PyDy's documentation examples are not installed with PyDy, so these
functions rebuild three of them with ``sympy.physics.mechanics``, following
the examples' derivations: the three link conical pendulum (which simulates
with ``generate_ode_function(kane.forcing_full, q, u, constants,
mass_matrix=kane.mass_matrix_full, generator='cython',
linear_sys_solver='sympy')`` and ``odeint``), Astrobee (a free rigid body
that imports ``generate_ode_function`` from
``pydy.codegen.ode_function_generators``) and the Carvallo-Whipple bicycle
(``System(kane).generate_ode_function(generator='cython',
linear_sys_solver='sympy:CRAMER')``). Nothing else here; the tests and
``benchmarks/pydy_rhs.py`` use them.
"""

from types import SimpleNamespace

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me


def three_link_conical_pendulum(n=3):
    """Links (cylinders) joined by bobs, each link oriented by two space-fixed angles."""
    alpha = me.dynamicsymbols(f"alpha:{n}")
    beta = me.dynamicsymbols(f"beta:{n}")
    omega = me.dynamicsymbols(f"omega:{n}")
    delta = me.dynamicsymbols(f"delta:{n}")
    m_bob = sm.symbols(f"m:{n}")
    l = sm.symbols(f"l:{n}")
    m_link = sm.symbols(f"M:{n}")
    Ixx, Iyy, Izz = (sm.symbols(f"{name}:{n}") for name in ("Ixx", "Iyy", "Izz"))
    g = sm.symbols("g")
    I = me.ReferenceFrame("I")
    frames, parent = [], I
    for i, name in enumerate("ABC"[:n]):
        frame = me.ReferenceFrame(name)
        frame.orient(parent, "Space", [alpha[i], beta[i], 0], "ZXY")
        frames.append(frame)
        parent = frame
    kinematic_differentials = []
    for i in range(n):
        kinematic_differentials.append(omega[i] - alpha[i].diff())
        kinematic_differentials.append(delta[i] - beta[i].diff())
    for i, frame in enumerate(frames):
        frame.set_ang_vel(I, omega[i] * I.z + delta[i] * I.x)
    O = me.Point("O")
    O.set_vel(I, 0)
    points, centres, base = [], [], O
    for i, frame in enumerate(frames):
        joint = base.locatenew(f"P{i + 1}", -l[i] * frame.y)
        joint.v2pt_theory(base, I, frame)
        centre = base.locatenew(f"P_link{i + 1}", -l[i] / 2 * frame.y)
        centre.v2pt_theory(base, I, frame)
        points.append(joint)
        centres.append(centre)
        base = joint
    particles = [me.Particle(f"Pa{i + 1}", points[i], m_bob[i]) for i in range(n)]
    links = [me.RigidBody(f"link{i + 1}", centres[i], frames[i], m_link[i],
                          (me.inertia(frames[i], Ixx[i], Iyy[i], Izz[i]), centres[i]))
             for i in range(n)]
    forces = [(p.point, -p.mass * g * I.y) for p in particles]
    forces += [(b.masscenter, -b.mass * g * I.y) for b in links]
    q, u = alpha + beta, omega + delta
    kane = me.KanesMethod(I, q_ind=q, u_ind=u, kd_eqs=kinematic_differentials)
    kane.kanes_equations(links + particles, loads=forces)
    param_syms = []
    for par_seq in [l, m_bob, m_link, Ixx, Iyy, Izz, (g,)]:
        param_syms += list(par_seq)
    link_length, link_mass, link_radius = 10.0, 10.0, 0.5
    link_ixx = 1.0 / 12.0 * link_mass * (3.0 * link_radius**2 + link_length**2)
    link_iyy = link_mass * link_radius**2
    param_vals = ([link_length] * n + [5.0] * n + [link_mass] * n + [link_ixx] * n
                  + [link_iyy] * n + [link_ixx] * n + [9.8])
    x0 = np.hstack((np.ones(2 * n) * np.radians(10.0), np.zeros(2 * n)))
    times = np.linspace(0.0, 10.0, num=600)
    return SimpleNamespace(kane=kane, q=q, u=u, param_syms=param_syms,
                           param_vals=param_vals, x0=x0, times=times, links=links,
                           particles=particles, I=I, O=O, link_radius=link_radius,
                           link_length=link_length)


def astrobee():
    """A free-flying cube: position and body-fixed xyz angles, forces and torques specified."""
    ISS = me.ReferenceFrame("N")
    B = me.ReferenceFrame("B")
    q1, q2, q3 = me.dynamicsymbols("q1:4")
    B.orient(ISS, "Body", (q1, q2, q3), "xyz")
    O = me.Point("O")
    O.set_vel(ISS, 0)
    x, y, z = me.dynamicsymbols("x, y, z")
    C = O.locatenew("C", x * ISS.x + y * ISS.y + z * ISS.z)
    ux, uy, uz = me.dynamicsymbols("u_x u_y u_z")
    u1, u2, u3 = me.dynamicsymbols("u_1 u_2 u_3")
    kinematics = [sm.Eq(ux, x.diff()), sm.Eq(uy, y.diff()), sm.Eq(uz, z.diff()),
                  sm.Eq(u1, q1.diff()), sm.Eq(u2, q2.diff()), sm.Eq(u3, q3.diff())]
    u = sm.solve(kinematics, x.diff(), y.diff(), z.diff(), q1.diff(), q2.diff(), q3.diff())
    C.set_vel(ISS, C.pos_from(O).dt(ISS).subs(u))
    B.set_ang_vel(ISS, B.ang_vel_in(ISS).subs(u))
    m = sm.symbols("m")
    Ix, Iy, Iz = sm.symbols("I_x, I_y, I_z")
    forces = me.dynamicsymbols("Fmag_x, Fmag_y, Fmag_z")
    torques = me.dynamicsymbols("Tmag_1, Tmag_2, Tmag_3")
    body = me.RigidBody("body", C, B, m, (me.inertia(B, Ix, Iy, Iz), C))
    loads = [(C, forces[0] * ISS.x), (C, forces[1] * ISS.y), (C, forces[2] * ISS.z),
             (B, torques[0] * B.x), (B, torques[1] * B.y), (B, torques[2] * B.z)]
    kdes = [k.rhs - k.lhs for k in kinematics]
    kane = me.KanesMethod(ISS, (x, y, z, q1, q2, q3), (ux, uy, uz, u1, u2, u3), kd_eqs=kdes)
    kane.kanes_equations([body], loads=loads)
    return SimpleNamespace(kane=kane, ISS=ISS, O=O, B=B, C=C,
                           constants={Ix: 0.1083, Iy: 0.1083, Iz: 0.1083, m: 7},
                           initial_conditions={ux: 0.2, u3: 0.5},
                           specifieds=dict.fromkeys(forces + torques, 0.0),
                           times=np.linspace(0.0, 50.0, num=1000))


def carvallo_whipple():
    """The Whipple bicycle (Moore 2012's conventions), Baumgarte-stabilised, Cramer's solver."""
    N, A, B, C, D, E, F = (me.ReferenceFrame(name) for name in "NABCDEF")
    q1, q2, q3, q4, q5, q6, q7, q8 = me.dynamicsymbols("q1:9")
    u1, u2, u3, u4, u5, u6, u7, u8 = me.dynamicsymbols("u1:9")
    A.orient(N, "Axis", (q3, N.z))
    B.orient(A, "Axis", (q4, A.x))
    C.orient(B, "Axis", (q5, B.y))
    E.orient(C, "Axis", (q7, C.z))
    rf, rr = sm.symbols("rf rr")
    d1, d2, d3 = sm.symbols("d1 d2 d3")
    l1, l2, l3, l4 = sm.symbols("l1 l2 l3 l4")
    g = sm.symbols("g")
    mc, md, me_, mf = sm.symbols("mc md me mf")
    ic11, ic22, ic33, ic31 = sm.symbols("ic11 ic22 ic33 ic31")
    id11, id22 = sm.symbols("id11 id22")
    ie11, ie22, ie33, ie31 = sm.symbols("ie11 ie22 ie33 ie31")
    if11, if22 = sm.symbols("if11 if22")
    T4, T6, T7 = me.dynamicsymbols("T4 T6 T7")
    o = me.Point("o")
    dn = o.locatenew("dn", q1 * N.x + q2 * N.y)
    do = dn.locatenew("do", -rr * B.z)
    co = do.locatenew("co", l1 * C.x + l2 * C.z)
    ce = do.locatenew("ce", d1 * C.x)
    fo = ce.locatenew("fo", d2 * E.z + d3 * E.x)
    eo = fo.locatenew("eo", l3 * E.x + l4 * E.z)
    fn = fo.locatenew("fn", rf * E.y.cross(A.z).cross(E.y).normalize())
    holonomic = fn.pos_from(dn).dot(A.z)
    t = me.dynamicsymbols._t
    kinematical = [q1.diff(t) - u1, q2.diff(t) - u2, q3.diff(t) - u3, q4.diff(t) - u4,
                   q5.diff(t) - u5, q7.diff(t) - u7]
    A.set_ang_vel(N, u3 * N.z)
    B.set_ang_vel(A, u4 * A.x)
    C.set_ang_vel(B, u5 * B.y)
    D.set_ang_vel(C, u6 * C.y)
    E.set_ang_vel(C, u7 * C.z)
    F.set_ang_vel(E, u8 * E.y)
    o.set_vel(N, 0 * N.x)
    dn.set_vel(N, u1 * N.x + u2 * N.y)
    do.v2pt_theory(dn, N, C)
    co.v2pt_theory(do, N, C)
    ce.v2pt_theory(do, N, C)
    fo.v2pt_theory(ce, N, E)
    eo.v2pt_theory(fo, N, E)
    N_v_dn = do.vel(N) + D.ang_vel_in(N).cross(dn.pos_from(do))
    N_v_fn = fo.vel(N) + F.ang_vel_in(N).cross(fn.pos_from(fo))
    nonholonomic = [N_v_dn.dot(A.x), N_v_dn.dot(A.y), N_v_fn.dot(A.x), N_v_fn.dot(A.y),
                    N_v_fn.dot(A.z)]
    bodies = [
        me.RigidBody("Rear Frame", co, C, mc, (me.inertia(C, ic11, ic22, ic33, 0, 0, ic31), co)),
        me.RigidBody("Rear Wheel", do, D, md, (me.inertia(C, id11, id22, id11, 0, 0, 0), do)),
        me.RigidBody("Front Frame", eo, E, me_, (me.inertia(E, ie11, ie22, ie33, 0, 0, ie31),
                                                 eo)),
        me.RigidBody("Front Wheel", fo, F, mf, (me.inertia(E, if11, if22, if11, 0, 0, 0), fo)),
    ]
    loads = [(co, mc * g * A.z), (do, md * g * A.z), (eo, me_ * g * A.z), (fo, mf * g * A.z),
             (C, T4 * A.x - T6 * B.y - T7 * C.z), (D, T6 * C.y), (E, T7 * C.z)]
    acc_constraints = [c.diff(t) for c in nonholonomic]
    alpha = sm.symbols("alpha")
    acc_constraints[-1] += 2 * alpha * nonholonomic[-1] + alpha**2 * holonomic
    kane = me.KanesMethod(N, [q1, q2, q3, q4, q7], [u4, u6, u7], kd_eqs=kinematical,
                          q_dependent=[q5], configuration_constraints=[holonomic],
                          u_dependent=[u1, u2, u3, u5, u8], velocity_constraints=nonholonomic,
                          acceleration_constraints=acc_constraints, constraint_solver="CRAMER")
    kane.kanes_equations(bodies, loads)
    constants = {
        rf: 0.35, rr: 0.3, d1: 0.9534570696121849, d3: 0.03207142672761929,
        d2: 0.2676445084476887, l1: 0.4707271515135145, l2: -0.47792881146460797,
        l4: -0.3699518200282974, l3: -0.00597083392418685, mc: 85.0, md: 2.0, me_: 4.0,
        mf: 3.0, id11: 0.0603, id22: 0.12, if11: 0.1405, if22: 0.28,
        ic11: 7.178169776497895, ic22: 11.0, ic31: 3.8225535938357873,
        ic33: 4.821830223502103, ie11: 0.05841337700152972, ie22: 0.06,
        ie31: 0.009119225261946298, ie33: 0.007586622998470264, g: 9.81, alpha: 10.0}
    initial_speed, initial_roll_rate = 4.6, 0.5
    pitch_guess, wheel_speed_guess = np.deg2rad(20.0), -initial_speed / 0.3
    initial_conditions = {q1: 0.0, q2: 0.0, q3: 0.0, q4: 0.0, q5: pitch_guess, q7: 0.0,
                          u1: initial_speed, u2: 0.0, u3: 0.0, u4: initial_roll_rate,
                          u5: 0.0, u6: wheel_speed_guess, u7: 0.0, u8: wheel_speed_guess}
    return SimpleNamespace(kane=kane, constants=constants, initial_conditions=initial_conditions,
                           times=np.linspace(0.0, 10.0, num=300), u1=u1, q3=q3)
