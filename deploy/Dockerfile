# The study's worker image: this repository with its pinned requirements (the ones scripts/setup
# installs), on Ray's own Python 3.11 image so that the Ray on the head and the workers match ours.
# Build from the repository root:  docker build -f deploy/Dockerfile -t lrm_nav-study:latest .
FROM rayproject/ray:2.60.0-py311
WORKDIR /home/ray/lrm_nav
COPY --chown=ray:users requirements.txt ./
COPY --chown=ray:users requirements/torch.txt ./requirements/
# torch first, from PyTorch's CPU index: the study needs no GPU, and PyPI's torch is a multi-GB CUDA build.
RUN pip install --no-cache-dir --index-url https://download.pytorch.org/whl/cpu -r requirements/torch.txt \
 && pip install --no-cache-dir -r requirements.txt
COPY --chown=ray:users . .
RUN pip install --no-cache-dir --no-deps -e .
