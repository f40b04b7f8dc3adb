# Run a scene through the whole pipeline (`flexbody run`: build if stale → simulate → plot):
#   docker compose -f docker/compose.yaml run --rm pipeline cantilever_spinup
#   docker compose -f docker/compose.yaml run --rm pipeline scenes/my_scene.toml
# Results land in ./out/<scene> on the host (the image's working folder is the out volume).
services:
  pipeline:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: flexbody:latest
    volumes:
      - ../out:/opt/flexbody/out
    command: ["cantilever_spinup"]
