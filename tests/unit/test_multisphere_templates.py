"""Multisphere templates (issue 20): mass properties of the union of member spheres, exact without
overlaps and by a converged quasi-Monte-Carlo integral with them; templates that fall apart refused."""

import math

import numpy as np
import pytest

from dembody.particles.multisphere import WHEAT, Template, line_template, mass_properties

RHO, R = 1300.0, 2e-3


def test_touching_spheres_exact_and_the_qmc_integral_agree():
    """Two touching spheres: m = 2 m_s, I along the axis 2 (2/5) m_s r^2, across 2 ((2/5) m_s r^2 +
    m_s r^2) exactly; the quasi-Monte-Carlo integral of the same union within its 1e-3 tolerance
    (volume and principal moments; the parallel-axis check of the integrator): measured -4e-4 and
    7e-4 at 65,536 points; asserted within 2e-3 and 3e-3."""
    t = line_template(2, R, 2 * R)
    m_s = RHO * 4 / 3 * math.pi * R ** 3
    exact = mass_properties(t, RHO)
    assert exact.method == "exact" and exact.mass == pytest.approx(2 * m_s, rel=1e-14)
    assert exact.principal_moments == pytest.approx([0.8 * m_s * R * R, 2.8 * m_s * R * R, 2.8 * m_s * R * R],
                                                    rel=1e-12)
    qmc = mass_properties(t, RHO, method="qmc")
    assert qmc.converged and qmc.samples >= 2 ** 15
    assert qmc.volume == pytest.approx(exact.volume, rel=2e-3)
    assert qmc.principal_moments == pytest.approx(exact.principal_moments, rel=3e-3)
    assert np.linalg.norm(qmc.centre_of_mass) < 1e-3 * R


def test_overlapping_spheres_converge_to_the_lens_formula():
    """Two spheres of radius r at distance d = r overlap in a lens of pi (4 r + d)(2 r - d)^2 / 12; the
    union's volume is 2 V_s less it: the quasi-Monte-Carlo integral within 2e-3 (its tolerance 1e-3
    between doublings; measured -3e-4), the centre of mass on the midpoint by symmetry."""
    d = R
    t = Template([[-0.5 * d, 0, 0], [0.5 * d, 0, 0]], [R, R])
    assert t.overlapping()
    props = mass_properties(t, RHO)
    lens = math.pi * (4 * R + d) * (2 * R - d) ** 2 / 12
    assert props.method == "qmc" and props.converged
    assert props.volume == pytest.approx(2 * 4 / 3 * math.pi * R ** 3 - lens, rel=2e-3)
    assert np.abs(props.centre_of_mass).max() < 2e-3 * R
    i_axis, i_a, i_b = props.principal_moments
    assert i_a == pytest.approx(i_b, rel=3e-3) and i_axis < i_a


def test_the_wheat_template_is_an_elongated_grain():
    """The wheat template: 5 spheres, 6.8 mm long, 3.2 mm thick, aspect ratio 2.1 (wheat kernels are
    6-7 mm by about 3 mm); one connected cluster with overlaps."""
    assert WHEAT.count == 5 and WHEAT.overlapping()
    assert WHEAT.aspect_ratio() == pytest.approx(6.8 / 3.2, rel=1e-3)
    props = mass_properties(WHEAT, 1400.0)
    assert props.converged and props.principal_moments[0] < 0.5 * props.principal_moments[1]


def test_templates_that_fall_apart_or_have_bad_radii_are_refused():
    with pytest.raises(ValueError, match=r"spheres \[1\] touch no other sphere"):
        Template([[0, 0, 0], [5 * R, 0, 0]], [R, R])
    with pytest.raises(ValueError, match=r"radii = \[0.002, 0.0\] m; allowed: all > 0"):
        Template([[0, 0, 0], [R, 0, 0]], [R, 0.0])
    with pytest.raises(ValueError, match="one radius per sphere"):
        Template([[0, 0, 0], [R, 0, 0]], [R])
    with pytest.raises(ValueError, match="overlapping spheres; allowed: 'qmc'"):
        mass_properties(WHEAT, 1400.0, method="exact")


def test_aspect_template_has_its_length_width_and_volume_equal_sphere():
    """Three spheres on a line, 4 mm end to end, aspect 2: radius 1 mm, centres 1 mm apart; aspect
    ratio from the principal axes 2 (QMC axes, 1e-3); the sphere of equal volume has the union's
    volume: 3 spheres less two lenses, V = 4 pi r^3 - 2 pi (4 r + d)(2 r - d)^2 / 12 (1e-3)."""
    from dembody.particles.multisphere import aspect_template, equal_volume_diameter

    t = aspect_template(4e-3, 2.0, 3)
    assert np.allclose(t.radii, 1e-3) and np.allclose(t.offsets[:, 0], [-1e-3, 0.0, 1e-3])
    assert t.aspect_ratio() == pytest.approx(2.0, rel=1e-3)
    r, d = 1e-3, 1e-3
    union = 3 * 4 / 3 * math.pi * r ** 3 - 2 * math.pi * (4 * r + d) * (2 * r - d) ** 2 / 12
    assert math.pi / 6 * equal_volume_diameter(t) ** 3 == pytest.approx(union, rel=1e-3)
    for bad in ({"aspect": 0.5}, {"length": -1.0}, {"members": 1}):
        with pytest.raises(ValueError, match="allowed"):
            aspect_template(**({"length": 4e-3, "aspect": 2.0, "members": 3} | bad))


def test_a_cylinder_lift_of_grains_fills_the_column_with_whole_grains():
    """`grain_aspect` swaps the spheres for grains: as many as fill the column to its fill height at
    the packing fraction (volume pi R^2 H phi over the grain volume), in a packing region tall enough
    for their bounding spheres; an aspect below 1 is refused before anything runs."""
    from dembody.calibration.common import BulkParameters
    from dembody.calibration.cylinder_lift import config_for, cylinder_lift_case

    config = config_for("quick", grain_aspect=2.0)
    case = cylinder_lift_case(BulkParameters(), config)
    volume = mass_properties(config.grain_template(), 1.0).volume
    radius, height = 0.5 * config.cylinder_diameter, config.fill_ratio * config.cylinder_diameter
    assert not case.particles and case.grains[0].count == round(math.pi * radius ** 2 * height * 0.6 / volume)
    with pytest.raises(ValueError, match="aspect"):
        config_for("quick", grain_aspect=0.5)


def test_wheat_parameters_and_the_wheat_cylinder_lift_are_those_of_table_5_5():
    """BulkParameters.wheat: friction 0.5, rolling 0.3, wall 0.47, solid density 743 / (1 - 0.402);
    a cylinder-lift config of WHEAT grains uses the template and is refused in a cylinder narrower
    than 10 grain lengths (6.8 mm: 68 mm), naming the field; grain and grain_aspect together are refused."""
    from dembody.calibration.common import BulkParameters
    from dembody.calibration.cylinder_lift import config_for

    w = BulkParameters.wheat()
    assert (w.friction, w.rolling_friction, w.wall_friction) == (0.5, 0.3, 0.47)
    assert w.density == pytest.approx(743.0 / (1 - 0.402), rel=1e-12)
    assert BulkParameters.wheat(friction=0.6).friction == 0.6
    c = config_for("full", grain="wheat", min_diameter=0.0068, max_diameter=0.0068, cylinder_diameter=0.07)
    assert c.grain_template() is WHEAT
    with pytest.raises(ValueError, match="cylinder_diameter = 0.06 m is invalid.*0.068 m"):
        config_for("reduced", grain="wheat", min_diameter=0.0068, max_diameter=0.0068)
    with pytest.raises(ValueError, match="grain = 'wheat' with grain_aspect = 2"):
        config_for("full", grain="wheat", grain_aspect=2.0, min_diameter=0.0068, max_diameter=0.0068)
    with pytest.raises(ValueError, match="grain = 'rice'"):
        config_for("full", grain="rice", min_diameter=0.0068, max_diameter=0.0068)
