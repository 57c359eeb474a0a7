# The image of docs/cluster/bench-job.yaml:
#   docker build -f docs/cluster/Dockerfile -t nngtl:latest .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked

FROM debian:bookworm-slim
COPY --from=build /src/target/release/nngtl /usr/local/bin/nngtl
COPY models /opt/nngtl/models
ENTRYPOINT []
