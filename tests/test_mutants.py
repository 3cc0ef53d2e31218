"""The mutation harness (verification/mutants.py): every mutant's and probe's text is in today's source
exactly once, and a handful of mutants, run end to end against the conformance suite, are caught by
the cases meant for them at both profiles, while a rounding probe passes."""

import pytest

from verification import mutants

BY_NAME = {mutant.name: mutant for mutant in (*mutants.MUTANTS, *mutants.PROBES)}


def test_there_are_at_least_thirty_five_distinct_mutants_and_some_probes_of_each_profile():
    assert len(BY_NAME) == len(mutants.MUTANTS) + len(mutants.PROBES) and len(mutants.MUTANTS) >= 35
    changes = (*mutants.MUTANTS, *mutants.PROBES)
    assert len({(m.file, m.original) for m in changes}) == len(changes)
    assert all(m.passes_at is None for m in mutants.MUTANTS)
    assert {m.passes_at for m in mutants.PROBES} == set(mutants.PROFILES)


@pytest.mark.parametrize("mutant", (*mutants.MUTANTS, *mutants.PROBES), ids=lambda mutant: mutant.name)
def test_each_mutants_text_occurs_exactly_once_in_todays_source(mutant):
    assert (mutants.PACKAGE / mutant.file).read_text().count(mutant.original) == 1


def test_a_mutant_whose_text_is_not_found_is_refused(tmp_path):
    missing = mutants.Mutant("nowhere", "physics/kernel.py", "no such text", "", "changes nothing")
    with pytest.raises(ValueError, match="occurs 0 times in sphref/physics/kernel.py, not once"):
        mutants.mutated_copy(missing, tmp_path)


CAUGHT_BY = {  # mutant: a (case, answer, field) that must catch it at fp64 and at fp32
    "tension-across-contact": ("contact-parting", "rates.npz", "dvdt_contact"),
    "plastic-work-trapezoid": ("yield-with-hardening", "rates.npz", "return_plastic_work"),
    "eq6-mass-of-a": ("two-materials-in-contact", "rates.npz", "dvdt_contact"),
    "shear-modulus-of-particle-0": ("two-materials-in-contact", "rates.npz", "dSdt"),
    "cfl-shear-wave-speed": ("own-time-step", "step_1.npz", "x"),
    "total-lagrangian-3d-inverse-transposed": ("total-lagrangian-3d", "rates.npz", "dvdt_total_lagrangian"),
}


@pytest.mark.slow  # seven changed copies of sphref, each through the conformance suite at both profiles: a minute
def test_a_handful_of_mutants_are_caught_where_expected_and_a_rounding_probe_passes():
    results = mutants.run([BY_NAME[name] for name in CAUGHT_BY], [BY_NAME["fused-approach-dot-product"]],
                          log=lambda line: None)
    for profile, control in results["controls"].items():
        assert not control["failing"][profile] and not control["subprocess_error"], control
    for result in results["mutants"]:
        assert not result["subprocess_error"] and result["as_expected"], result
        case, answer, field = CAUGHT_BY[result["mutant"]]
        for profile in mutants.PROFILES:
            assert any(f["case"] == case and f["answer"] == answer and field in f["fields"]
                       for f in result["failing"][profile]), (profile, result)
    [probe] = results["probes"]
    assert probe["as_expected"] and not probe["failing"]["fp64"], probe
