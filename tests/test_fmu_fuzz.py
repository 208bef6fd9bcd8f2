"""FMUs that no call sequence can crash: seeded random FMI 2 and FMI 3 call sequences, each in
a child process (tests/fmu_fuzz.py), on the controller's and the plant's own binaries and under
AddressSanitizer and UBSan."""

import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import fmu_fuzz

FUZZ = Path(__file__).with_name("fmu_fuzz.py")


@pytest.fixture(scope="module")
def binaries(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    schedule = fmu_fuzz.fuzz_schedule(tmp / "s.vics")
    return {(fmu, fmi): fmu_fuzz.unpack_fmu(fmu, schedule, tmp, fmi)
            for fmu in ("controller", "plant") for fmi in (2, 3)}


@pytest.mark.parametrize("fmi", (2, 3))
def test_the_sequence_that_crashed_returns_errors(binaries, fmi):
    """enterInitializationMode, getReal, setInteger(mode, -1), getReal: a segfault once."""
    binary, res = binaries["controller", fmi]
    library = ctypes.CDLL(str(binary))
    status = fmu_fuzz._child(lambda: fmu_fuzz.known_crash(library, res, fmi))
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0


@pytest.mark.parametrize("fmu", ("controller", "plant"))
@pytest.mark.parametrize("fmi", (2, 3))
def test_random_call_sequences_neither_crash_nor_hang(binaries, fmu, fmi):
    binary, res = binaries[fmu, fmi]
    assert fmu_fuzz.run(binary, res, fmi, sequences=300, seed=20261213, fmu=fmu) == []


@pytest.mark.skipif(not shutil.which("cc"), reason="needs a C compiler")
@pytest.mark.parametrize("fmu", ("controller", "plant"))
def test_random_call_sequences_under_address_sanitizer_and_ubsan(fmu):
    runtime = subprocess.run(["cc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True).stdout.strip()
    if not Path(runtime).is_file():
        pytest.skip("the compiler has no AddressSanitizer runtime")
    result = subprocess.run([sys.executable, str(FUZZ), "--sanitize", "--fmu", fmu,
                             "--sequences", "150", "--seed", "7"], capture_output=True,
                            text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr[-3000:]
    assert "FMI 2: 150 sequences, no problem" in result.stdout
    assert "FMI 3: 150 sequences, no problem" in result.stdout
