# crashsweep in a container, for the Kubernetes Indexed Job (deploy/k8s_indexed_job.yaml) or any
# batch system that runs images. Build from the repository root:
#   docker build -f deploy/Dockerfile -t crashsweep:0.1.0 .
#   docker run --rm crashsweep:0.1.0 devices        # lavapipe's adapter "llvmpipe"
#   docker run --rm -v $PWD/results:/results crashsweep:0.1.0 \
#       sweep /app/configs/sweep_default.toml --out /results/sweep
# Stage 1 builds the binary with the locked dependencies (Rust 1.89 or newer: the locked
# nalgebra and statrs need it); stage 2 is a slim Debian with Mesa's Vulkan drivers (lavapipe,
# the GPU path on the CPU; a node's NVIDIA driver is mounted by the NVIDIA container toolkit)
# and the binary, the configs under /app/configs. The binary is built for x86-64-v3
# (.cargo/config.toml); for an older CPU build with --build-arg RUSTFLAGS="-C target-cpu=x86-64".

FROM rust:1.89-bookworm AS build
ARG RUSTFLAGS=
ENV RUSTFLAGS=${RUSTFLAGS}
WORKDIR /src
# Everything the manifest names (its bench and test targets must exist even when only the
# binary is built), then the build.
COPY Cargo.toml Cargo.lock ./
COPY .cargo .cargo
COPY src src
COPY shaders shaders
COPY benches benches
COPY tests tests
COPY configs configs
RUN cargo build --release --locked --bin crashsweep

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/crashsweep /usr/local/bin/crashsweep
COPY configs /app/configs
WORKDIR /app
# Mesa warns without a runtime directory; crashsweep makes a private one when none is set.
ENTRYPOINT ["crashsweep"]
CMD ["--help"]
