# The mavsitl stack (`sitl` and `autopilot`) as one image. Build from the repository root, the
# build context (.dockerignore there keeps .git, venvs and caches out):
#
#   docker build -f docker/Dockerfile -t mavsitl .
#   docker run --rm -it --network host mavsitl           # = sitl up on the host's loopback
#
# Every endpoint the stack opens is on 127.0.0.1 (docs/usage.md, ports), so the container
# needs the host's network namespace for a ground station on the host to hear the autopilots:
# docs/docker.md.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# The project, installed like any user installs it (README: python -m pip install .).
WORKDIR /opt/mavsitl
COPY . .
RUN pip install --no-cache-dir .

# A non-root user; numba writes its compiled kernels (first start: about a minute) to a cache
# it owns, since site-packages belongs to root.
RUN useradd --create-home --uid 1000 --user-group sitl \
    && mkdir -p /data \
    && chown sitl:sitl /data
USER sitl
ENV NUMBA_CACHE_DIR=/home/sitl/.cache/numba
RUN mkdir -p "$NUMBA_CACHE_DIR"

# Recordings (`sitl record --out /data/...`) go here; children import the installed package,
# never the copied sources (`python -m` puts the working directory first on sys.path).
WORKDIR /data

ENTRYPOINT ["sitl"]
CMD ["up", "--airframe", "quad_x", "--vehicles", "1", "--speed", "1", \
     "--zenoh-listen", "tcp/127.0.0.1:7447"]
