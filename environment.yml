# The environment of requirements.txt for conda users (keep the two in step;
# tests/book/test_project_files.py checks that they agree).
#   conda env create -f environment.yml && conda activate passive-last-joint
#   jupyter-book build --all -W -n --keep-going .   # what `make book` runs
#   pytest tests                                    # the unit and property tests
# (`make` itself sets up its own .venv from requirements.txt instead.)
name: passive-last-joint
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - make
  - pip:
      - jupyter-book==1.0.4.post1
      - sphinx==7.4.7
      - myst-parser==3.0.1
      - myst-nb==1.4.0
      - sphinx-book-theme==1.3.0
      - pydata-sphinx-theme==0.17.1
      - sphinxcontrib-bibtex==2.7.0
      - docutils==0.21.2
      - jupyter-cache==1.0.1
      - nbclient==0.11.0
      - ipykernel==7.4.0
      - jupytext==1.19.7
      - nbmake==1.5.5
      - pytest==9.2.0
      - hypothesis==6.170.40
      - pytest-xdist==3.8.0
      - import-linter==2.16
      - grimp==3.21
      - numpy==2.4.6
      - scipy==1.17.1
      - sympy==1.14.0
      - control==0.10.2
      - matplotlib==3.11.2
      - mujoco==3.17.0
      - casadi==3.7.2
      - numba==0.68.1
      - mutmut==3.8.1
      - dask==2026.8.0
      - distributed==2026.8.0
      - -e .
