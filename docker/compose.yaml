# Run a scene through the whole pipeline (preprocess → dynamics) in the image:
#   docker compose -f docker/compose.yaml run --rm pipeline cantilever_spinup
#   docker compose -f docker/compose.yaml run --rm pipeline scenes/my_scene.toml
# Results land in ./out on the host.
services:
  pipeline:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: flexbody:latest
    volumes:
      - ../out:/opt/flexbody/out
    command: ["cantilever_spinup"]
