# flexbody pipeline image: Debian 12 + Debian's FEniCSx stack, set up by the SAME
# script the README and CI use (scripts/setup.sh), so what CI tests is what runs here.
#   docker compose -f docker/compose.yaml run --rm pipeline my_scene.toml   (or docker-compose)
# The entry point is `flexbody run`, in the folder the compose file mounts (/work: the
# caller's current folder), as the calling user.  docs/docker.md says how to build and
# check it (scripts/check_docker.sh).
FROM debian:bookworm-slim

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    MPLBACKEND=Agg \
    OMPI_ALLOW_RUN_AS_ROOT=1 \
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    XDG_CACHE_HOME=/opt/flexbody/cache \
    HOME=/tmp

WORKDIR /opt/flexbody
# 1. Debian's packages (FEniCSx, gmsh, OpenBLAS): their own layer, so that a change of the
#    project or a pip failure does not repeat this 4–6 minute step.
COPY scripts/setup.sh scripts/setup.sh
RUN apt-get update -qq \
    && apt-get install -y -qq --no-install-recommends make ca-certificates \
    && FLEXBODY_SETUP_STAGE=system bash scripts/setup.sh \
    && rm -rf /var/lib/apt/lists/*

# 2. The project in its venv (no test tools: the tests are not in the image).  A build
#    machine behind a TLS-inspecting proxy hands its own CA certificates in as PIP_CERT_PEM
#    (the test-only wrapper scripts/check_docker.sh does); they are added to Debian's bundle
#    for pip in this step only and removed.
COPY pyproject.toml setup.py README.md Makefile ./
COPY flexbody ./flexbody
ARG PIP_CERT_PEM=""
RUN if [ -n "$PIP_CERT_PEM" ]; then \
        cat /etc/ssl/certs/ca-certificates.crt > /tmp/build-ca.pem \
        && printf '%s\n' "$PIP_CERT_PEM" >> /tmp/build-ca.pem && export PIP_CERT=/tmp/build-ca.pem; \
    fi \
    && FLEXBODY_TEST_TOOLS=0 bash scripts/setup.sh \
    && rm -f /tmp/build-ca.pem && rm -rf /var/lib/apt/lists/* /root/.cache

# 3. The shipped geometry and scenes, and the compiled forms of the shipped solid specs
#    (FFCx's cache, warm: a container run does not compile them again, and the cache
#    stays writable for forms a user's own spec needs).
COPY meshes ./meshes
COPY scenes ./scenes
RUN mkdir -p "$XDG_CACHE_HOME" /tmp/warm \
    && .venv/bin/flexbody build meshes/cantilever.toml -o /tmp/warm/c.h5 -q > /dev/null \
    && .venv/bin/flexbody build meshes/plate_with_hole.toml -o /tmp/warm/p.h5 -q > /dev/null \
    && rm -rf /tmp/warm && chmod -R a+rwX "$XDG_CACHE_HOME" \
    && rm -rf out && ln -s /work/out out
# the shipped scenes' models ("../out/NAME.h5") go to ./out/ of the mounted folder

WORKDIR /work
ENTRYPOINT ["/opt/flexbody/.venv/bin/flexbody", "run"]
CMD ["cantilever_spinup"]
