"""The one loader makes `import lammps` work inside the venv, with the packages we need."""

import subprocess
import sys

from analysis.lammps_env import lammps, lmp_executable, load_mpi, mpi_env, mpirun


def test_lammps_instance_has_granular_and_openmp():
    lmp = lammps()
    try:
        assert lmp.has_package("GRANULAR")
        assert lmp.has_package("OPENMP")
        assert lmp.has_style("pair", "granular")
        assert lmp.has_style("fix", "wall/gran")
        assert lmp.version() >= 20250722
    finally:
        lmp.close()


def test_mpi_library_comes_from_the_mpich_package():
    path = load_mpi()
    assert path.name == "libmpi.so.12" and path.exists()
    assert mpirun().exists()


def test_plain_import_fails_without_the_loader_and_works_with_it():
    # A fresh interpreter: importing lammps directly fails (that is the trap) ...
    bare = subprocess.run([sys.executable, "-c", "from lammps import lammps; lammps(cmdargs=['-screen','none'])"],
                          capture_output=True, text=True, env={k: v for k, v in mpi_env().items()
                                                              if k != "LD_LIBRARY_PATH"})
    good = subprocess.run([sys.executable, "-c",
                           "from analysis.lammps_env import lammps; l = lammps(); print(l.has_package('GRANULAR'))"],
                          capture_output=True, text=True)
    assert good.returncode == 0, good.stderr
    assert good.stdout.strip() == "True"
    # Without the loader it fails on libmpi.so.12, unless the system provides its own copy.
    if bare.returncode != 0:
        assert "libmpi.so.12" in bare.stderr


def test_lmp_binary_runs_with_mpi_env():
    out = subprocess.run([str(lmp_executable()), "-h"], capture_output=True, text=True, env=mpi_env(), timeout=60)
    assert out.returncode == 0
    assert "GRANULAR" in out.stdout
