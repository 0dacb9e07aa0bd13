"""How .fis files are read where MATLAB's behaviour is the rule (issue 25) and where a silent change was (issue 24/17).

MATLAB's readfis takes a section's NumMFs MF lines in file order (so a repeated ``MFk`` key is the next term),
and accepts a Sugeno output Range of [0 0] (a Sugeno output's range only sets the no-rule default, its middle).
Expected values are computed by hand from the Sugeno weighted average and the trimf formula.
"""
import warnings

import numpy as np
import pytest

import spherectl.fuzzy as F

SUGENO_00 = """[System]
Name='sug00'
Type='sugeno'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=2
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

[Input1]
Name='x'
Range=[0 10]
NumMFs=2
MF1='low':'trimf',[0 0 10]
MF2='high':'trimf',[0 10 10]

[Output1]
Name='y'
Range=[0 0]
NumMFs=2
MF1='a':'constant',[2]
MF2='b':'linear',[0.5 1]

[Rules]
1, 1 (1) : 1
2, 2 (1) : 1
"""


def test_sugeno_with_degenerate_output_range_reads_and_evaluates_as_matlab():
    fis = F.read_fis(SUGENO_00)
    x = np.array([0.0, 2.5, 7.0, 10.0])
    w1, w2 = 1 - x / 10, x / 10                       # trimf [0 0 10], [0 10 10]
    want = (w1 * 2.0 + w2 * (0.5 * x + 1.0)) / (w1 + w2)
    np.testing.assert_allclose(fis(x), want, rtol=0, atol=1e-12)
    assert fis.output.universe == (0.0, 0.0)
    back = F.read_fis(F.write_fis(fis))
    np.testing.assert_allclose(back(x), want, rtol=0, atol=1e-12)


def test_degenerate_range_is_still_refused_where_it_has_no_meaning():
    with pytest.raises(ValueError, match=r"\[Input1\] Range"):
        F.read_fis(SUGENO_00.replace("Range=[0 10]", "Range=[3 3]"))
    mamdani = SUGENO_00.replace("Type='sugeno'", "Type='mamdani'").replace("'wtaver'", "'centroid'").replace(
        "'constant',[2]", "'trimf',[0 1 2]").replace("'linear',[0.5 1]", "'trimf',[1 2 3]")
    with pytest.raises(ValueError, match=r"\[Output1\] Range"):
        F.read_fis(mamdani)


def _three_terms(keys):
    return f"""[System]
Name='rep'
Type='mamdani'
NumInputs=1
NumOutputs=1
NumRules=3
[Input1]
Name='x'
Range=[0 2]
NumMFs=3
{keys[0]}='a':'trimf',[-1 0 1]
{keys[1]}='b':'trimf',[0 1 2]
{keys[2]}='c':'trimf',[1 2 3]
[Output1]
Name='y'
Range=[0 2]
NumMFs=3
MF1='a':'trimf',[-1 0 1]
MF2='b':'trimf',[0 1 2]
MF3='c':'trimf',[1 2 3]
[Rules]
1, 1 (1) : 1
2, 2 (1) : 1
3, 3 (1) : 1
"""


def test_a_repeated_mf_key_is_the_next_term_as_matlab_reads_it():
    ref = F.read_fis(_three_terms(["MF1", "MF2", "MF3"]))
    with pytest.warns(F.FisNameWarning, match=r"line 13 \[Input1\] MF2: read as MF3"):
        rep = F.read_fis(_three_terms(["MF1", "MF2", "MF2"]))
    assert rep.inputs[0].labels == ("a", "b", "c")
    x = np.linspace(0, 2, 41)
    np.testing.assert_array_equal(rep(x), ref(x))
    with pytest.raises(ValueError, match=r"\[Input1\] .*4 MF lines for NumMFs=3"):
        F.read_fis(_three_terms(["MF1", "MF2", "MF3"]).replace("'c':'trimf',[1 2 3]\n[Output1]",
                                                               "'c':'trimf',[1 2 3]\nMF3='d':'trimf',[1 2 3]\n"
                                                               "[Output1]", 1))


# ------------------------------------------------------------------ issue 24, item 17
def test_a_section_beyond_num_outputs_is_refused():
    extra = SUGENO_00.replace("[Rules]", "[Output2]\nName='z'\nRange=[0 1]\nNumMFs=1\nMF1='k':'constant',[1]\n\n"
                                         "[Rules]")
    with pytest.raises(ValueError, match=r"\[Output2\]: beyond NumOutputs=1"):
        F.read_fis(extra)
    with pytest.raises(ValueError, match=r"\[Input2\]: beyond NumInputs=1"):
        F.read_fis(SUGENO_00.replace("[Output1]", "[Input2]\nName='u'\nRange=[0 1]\nNumMFs=0\n\n[Output1]"))


def test_renamed_names_are_reported():
    two = _three_terms(["MF1", "MF2", "MF3"]).replace("'c':'trimf',[1 2 3]\n[Output1]",
                                                     "'c':'trimf',[1 2 3]\n[Input2]\nName='x'\nRange=[0 1]\n"
                                                     "NumMFs=0\n[Output1]", 1).replace("NumInputs=1", "NumInputs=2")
    two = two.replace("1, 1 (1)", "1 0, 1 (1)").replace("2, 2 (1)", "2 0, 2 (1)").replace("3, 3 (1)", "3 0, 3 (1)")
    with pytest.warns(F.FisNameWarning, match=r"\[Input2\] Name: variable name 'x' read as 'x_2'"):
        fis = F.read_fis(two)
    assert fis.input_names == ["x", "x_2"]
    dup = _three_terms(["MF1", "MF2", "MF3"]).replace("'c':'trimf',[1 2 3]\n[Output1]", "'b':'trimf',[1 2 3]\n"
                                                      "[Output1]", 1)
    with pytest.warns(F.FisNameWarning, match=r"\[Input1\] MF3: term label 'b' read as 'b_2'"):
        F.read_fis(dup)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        F.read_fis(_three_terms(["MF1", "MF2", "MF3"]))  # nothing renamed: no warning


def test_a_nul_byte_in_a_name_is_refused():
    with pytest.raises(ValueError, match=r"line 8 \[Input1\] Name: variable name 'x\\x00y' contains control"):
        F.read_fis(_three_terms(["MF1", "MF2", "MF3"]).replace("Name='x'", "Name='x\x00y'"))
    with pytest.raises(ValueError, match=r"\[Output1\] MF2: term label 'b\\x00' contains control"):
        F.read_fis(_three_terms(["MF1", "MF2", "MF3"]).replace("MF2='b':'trimf',[0 1 2]\nMF3='c':'trimf',[1 2 3]\n"
                                                               "[Rules]", "MF2='b\x00':'trimf',[0 1 2]\n"
                                                               "MF3='c':'trimf',[1 2 3]\n[Rules]"))
