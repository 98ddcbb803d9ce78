#!/usr/bin/env python3
"""Writes a LIGGGHTS 3.8.0 input deck for one Granary case (stdlib only).

usage: make_deck.py CASE.json GEOMETRY.json OUTDIR MODE [--procs PX PY PZ] [--skin M]
                    [--stretch-s S] [--restart FILE] [--write-restart FILE] [--seed-offset K]

CASE.json      `run_case STUDY --print-case` (the expanded SiloCase, case_to_json)
GEOMETRY.json  what `write_silo_stl OUTDIR ...` printed (STL paths, outlet z)
MODE
  full        fill (stopper in), settle, remove the stopper, discharge until empty, jammed or
              run.max_discharge_time_s; writes OUTDIR/discharge.dat (every 100 steps)
  fill        fill and settle, then write_restart --restart FILE (default OUTDIR/settled.restart)
  stretch     read --restart FILE, remove the stopper, run one `run N` of --stretch-s seconds
              (its "Loop time" is the timed stretch); writes OUTDIR/discharge.dat, and with
              --write-restart FILE the state at the end (a flowing bed: later stretches read
              it, and as they define no stopper they go on discharging)

The model is the thesis one (section 5.2): pair_style gran model hertz tangential history
rolling_friction epsd2 for particles and walls, STL meshes for bin and hopper, a primitive zplane
stopper at the outlet, fix insert/rate/region in a cylinder with particledistribution/discrete by
mass fractions, massflow/mesh count once at the outlet (one fix per species).

Types: 1 coarse, 2 fines, 3 bin wall (and the stopper, as in Granary), 4 hopper wall.
Settle criterion as Granary's: (translational + rotational kinetic energy) / particles below
run.settle_kinetic_energy_per_particle_j, checked every 1000 steps.
"""
import json
import math
import os
import sys


def primes_from(n, count):
    out = []
    k = max(n, 10007)
    while len(out) < count:
        if k > 1 and all(k % d for d in range(2, int(math.isqrt(k)) + 1)):
            out.append(k)
        k += 1
    return out


def matrix(vals):
    """4x4 symmetric matrix dict {(i,j): v} -> LIGGGHTS peratomtypepair list (row major)."""
    return " ".join("%.10g" % vals[(min(i, j), max(i, j))] for i in range(1, 5) for j in range(1, 5))


def main(argv):
    args = list(argv[1:])
    opts = {"procs": None, "skin": None, "stretch": 0.2, "restart": None, "write_restart": None, "seed_offset": 0}
    pos = []

    def value(i, convert=str, count=1):
        """The option args[i]'s value(s), converted; a missing or malformed one exits naming it."""
        vals = args[i + 1:i + 1 + count]
        try:
            if len(vals) != count:
                raise ValueError("missing")
            out = [convert(v) for v in vals]
        except ValueError:
            sys.exit("make_deck: %s needs %d %s value(s), got %s" % (args[i], count, convert.__name__, vals))
        return out if count > 1 else out[0]

    i = 0
    while i < len(args):
        a = args[i]
        if a == "--procs":
            opts["procs"] = [str(v) for v in value(i, int, 3)]; i += 4
        elif a in ("--skin", "--stretch-s"):
            opts["skin" if a == "--skin" else "stretch"] = value(i, float); i += 2
        elif a in ("--restart", "--write-restart"):
            opts[a[2:].replace("-", "_")] = value(i); i += 2
        elif a == "--seed-offset":
            opts["seed_offset"] = value(i, int); i += 2
        else:
            pos.append(a); i += 1
    if len(pos) != 4 or pos[3] not in ("full", "fill", "stretch"):
        sys.exit(__doc__)
    case = json.load(open(pos[0]))
    geo = json.load(open(pos[1]))
    outdir, mode = pos[2], pos[3]
    os.makedirs(outdir, exist_ok=True)
    restart = opts["restart"] or os.path.join(outdir, "settled.restart")

    species = case["species"]
    for s in species:
        if s.get("distribution", "single") != "single":
            sys.exit("make_deck: only single-size species are supported (got %s)" % s["distribution"])
    run = case["run"]
    fill = case["filling"]
    con = case["contact"]
    if fill.get("protocol", "stream") != "stream":
        sys.exit("make_deck: only the stream filling protocol is supported")
    dt = run["time_step_s"]
    two = len(species) == 2
    dmin = min(s["diameter_m"] for s in species)
    skin = opts["skin"] if opts["skin"] is not None else 0.4 * dmin   # Granary's skin

    # Materials: particle species, then bin and hopper walls (same wall material).
    wall = con["wall_material"]
    mats = [species[0]["material"], species[1]["material"] if two else species[0]["material"], wall, wall]
    # Pairs: 1 coarse, 2 fines, 3 bin, 4 hopper.
    pairs = {(1, 1): con["coarse_coarse"], (1, 2): con["coarse_fines"], (2, 2): con["fines_fines"],
             (1, 3): con["coarse_bin"], (2, 3): con["fines_bin"],
             (1, 4): con["coarse_hopper"], (2, 4): con["fines_hopper"],
             (3, 3): con["coarse_bin"], (3, 4): con["coarse_bin"], (4, 4): con["coarse_hopper"]}
    rest = {k: v["restitution"] for k, v in pairs.items()}
    fric = {k: v["sliding_friction"] for k, v in pairs.items()}
    roll = {k: v["rolling_friction"] for k, v in pairs.items()}
    rm = con["rolling_model"]
    if rm == "none":
        model = "hertz tangential history"
    elif rm in ("epsd2", "cdt", "epsd"):
        model = "hertz tangential history rolling_friction %s" % rm
    else:
        sys.exit("make_deck: rolling model %s" % rm)

    rbin, zout = geo["bin_radius_m"], geo["outlet_z_m"]
    zlo = zout - 0.05                       # Granary removes particles 5 cm below the outlet
    zhi = max(geo["bin_height_m"], fill["region_z_max_m"]) + 0.005
    pad = 0.002
    seeds = primes_from(15485863 + 1000 * (int(run["seed"]) + opts["seed_offset"]), 4)

    # Particle count LIGGGHTS will insert: mass fractions -> number fractions.
    m = [s["material"]["density_kg_m3"] * math.pi / 6 * s["diameter_m"] ** 3 for s in species]
    f = [s["mass_fraction"] for s in species]
    w = [fk / mk for fk, mk in zip(f, m)]
    w = [x / sum(w) for x in w]
    n_expected = int(math.floor(case["fill_mass_kg"] / sum(wk * mk for wk, mk in zip(w, m))))

    L = []
    add = L.append
    add("# LIGGGHTS 3.8.0 deck written by bench/liggghts/make_deck.py for Granary case %s, mode %s" % (case["name"], mode))
    add("# expected particles: %d" % n_expected)
    add("atom_style granular")
    add("atom_modify map array")
    add("boundary f f f")
    add("newton off")
    add("communicate single vel yes")
    add("units si")
    if opts["procs"]:
        add("processors %s %s %s" % tuple(opts["procs"]))
    if mode == "stretch":
        add("read_restart %s" % restart)
    else:
        add("region domain block %.9g %.9g %.9g %.9g %.9g %.9g units box" % (-rbin - pad, rbin + pad, -rbin - pad, rbin + pad, zlo, zhi))
        add("create_box 4 domain")
    add("neighbor %.9g bin" % skin)
    add("neigh_modify delay 0")
    add("")
    add("fix m1 all property/global youngsModulus peratomtype %s" % " ".join("%.10g" % x["youngs_modulus_pa"] for x in mats))
    add("fix m2 all property/global poissonsRatio peratomtype %s" % " ".join("%.10g" % x["poisson_ratio"] for x in mats))
    add("fix m3 all property/global coefficientRestitution peratomtypepair 4 %s" % matrix(rest))
    add("fix m4 all property/global coefficientFriction peratomtypepair 4 %s" % matrix(fric))
    if rm != "none":
        add("fix m5 all property/global coefficientRollingFriction peratomtypepair 4 %s" % matrix(roll))
    if rm == "epsd":
        eta = {k: con.get("epsd_viscous_damping", 0.0) for k in pairs}
        add("fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 4 %s" % matrix(eta))
    add("")
    add("pair_style gran model %s" % model)
    add("pair_coeff * *")
    add("timestep %.10g" % dt)
    add("fix grav all gravity 9.81 vector 0.0 0.0 -1.0")
    add("fix integrate all nve/sphere")
    add("")
    add("fix bin all mesh/surface file %s type 3" % os.path.abspath(geo["bin_stl"]))
    add("fix hopper all mesh/surface file %s type 4" % os.path.abspath(geo["hopper_stl"]))
    add("fix outlet all mesh/surface file %s type 3" % os.path.abspath(geo["outlet_stl"]))
    add("fix walls all wall/gran model %s mesh n_meshes 2 meshes bin hopper" % model)
    if mode != "stretch":
        add("fix stopper all wall/gran model %s primitive type 3 zplane %.9g" % (model, zout))
    add("")
    add("compute kt all ke")
    add("compute kr all erotate/sphere")
    add("variable natoms equal atoms")
    add("variable kepp equal (c_kt+c_kr)/(atoms+1.0e-30)")
    # thermo at the end of every chunk keeps the computes current for the loop tests
    add("thermo_style custom step atoms c_kt c_kr cpu")
    add("thermo 1000")
    add("thermo_modify norm no lost ignore")
    add("")

    if mode in ("full", "fill"):
        add("fix pts1 all particletemplate/sphere %d atom_type 1 density constant %.10g radius constant %.10g"
            % (seeds[0], species[0]["material"]["density_kg_m3"], 0.5 * species[0]["diameter_m"]))
        dist = "pts1 %.10g" % f[0]
        if two:
            add("fix pts2 all particletemplate/sphere %d atom_type 2 density constant %.10g radius constant %.10g"
                % (seeds[1], species[1]["material"]["density_kg_m3"], 0.5 * species[1]["diameter_m"]))
            dist += " pts2 %.10g" % f[1]
        add("fix pdd all particledistribution/discrete %d %d %s" % (seeds[2], len(species), dist))
        add("region factory cylinder z 0 0 %.9g %.9g %.9g units box"
            % (fill["region_radius_m"], fill["region_z_min_m"], fill["region_z_max_m"]))
        add("fix ins all insert/rate/region seed %d distributiontemplate pdd mass %.10g particlerate %.10g "
            "insert_every %d overlapcheck yes vel constant 0. 0. %.10g region factory ntry_mc 10000"
            % (seeds[3], case["fill_mass_kg"], fill["insertion_rate_per_s"], fill["insert_every_steps"],
               fill["initial_velocity_z_m_s"]))
        chunks = int(math.ceil((run["max_fill_time_s"] + run["max_settle_time_s"]) / (1000 * dt)))
        add("# fill and settle: until the expected particles are in and the bed is at rest")
        add("variable ifill loop %d" % chunks)
        add("label fill")
        add("run 1000 pre no post no")
        add('if "${natoms} >= %d && ${kepp} < %.10g" then "jump SELF filled"'
            % (int(0.999 * n_expected), run["settle_kinetic_energy_per_particle_j"]))
        add("next ifill")
        add("jump SELF fill")
        add("label filled")
        add('print "GRANARY_SETTLED step $(step) time $(step*dt) atoms ${natoms} kepp ${kepp}"')
        add("unfix ins")
        if mode == "fill":
            add("write_restart %s" % restart)
            return finish(L, outdir)
    # discharge
    add("")
    if mode != "stretch":
        add("unfix stopper")
    if mode != "stretch":
        add("variable s0 equal $(step)")
    # groups are static in LIGGGHTS: define them once the particles exist
    add("group coarse type 1")
    add("group fines type 2")
    add("fix flowC coarse massflow/mesh mesh outlet count once point_at_outlet 0. 0. %.9g" % (zout - 1.0))
    add("fix flowF fines massflow/mesh mesh outlet count once point_at_outlet 0. 0. %.9g" % (zout - 1.0))
    add("variable tdis equal (step-%s)*dt" % ("${s0}" if mode != "stretch" else "0"))
    add("variable outC equal f_flowC[1]")
    add("variable outF equal f_flowF[1]")
    add("variable nC equal f_flowC[2]")
    add("variable nF equal f_flowF[2]")
    add("variable outall equal f_flowC[1]+f_flowF[1]")
    add('fix record all print 100 "${tdis} ${outC} ${outF} ${nC} ${nF} ${natoms}" file %s screen no title "t_s out_coarse_kg out_fines_kg n_coarse n_fines atoms"'
        % os.path.join(os.path.abspath(outdir), "discharge.dat"))
    if mode == "stretch":
        add("reset_timestep 0")   # after a restart it must come right before run
        add("run %d" % int(round(opts["stretch"] / dt)))
        if opts["write_restart"]:
            add("write_restart %s" % opts["write_restart"])
        return finish(L, outdir)
    # discharge until empty, jammed (nothing out for jam_time_s) or max_discharge_time_s
    chunk = 1000
    jam_chunks = max(1, int(math.ceil(run["jam_time_s"] / (chunk * dt))))
    add("variable idis loop %d" % int(math.ceil(run["max_discharge_time_s"] / (chunk * dt))))
    add("variable mprev equal -1")
    add("variable stall equal 0")
    add("label dis")
    add("run %d post no" % chunk)   # pre yes: massflow/print need their set-up
    add('if "${natoms} == 0" then "jump SELF disdone"')
    add('if "${outall} > ${mprev}" then "variable stall equal 0" else "variable stall equal $(v_stall+1)"')
    add("variable mprev equal ${outall}")
    add('if "${stall} >= %d" then "print GRANARY_JAMMED" "jump SELF disdone"' % jam_chunks)
    add("next idis")
    add("jump SELF dis")
    add("label disdone")
    add('print "GRANARY_DONE step $(step) time $(step*dt) atoms ${natoms}"')
    return finish(L, outdir)


def finish(lines, outdir):
    path = os.path.join(outdir, "in.silo")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
