# docker compose up: the rlc service with its SQLite database on a named volume.
# Binding 0.0.0.0 inside the container needs a token: set RLC_TOKEN in the environment or .env.
services:
  rlc:
    build: .
    image: rlc:latest
    ports:
      - "${RLC_PUBLISH:-127.0.0.1:8080}:8080"
    environment:
      RLC_TOKEN: "${RLC_TOKEN:?set RLC_TOKEN (clients send Authorization: Bearer <token>)}"
      RLC_WORKERS: "${RLC_WORKERS:-2}"
      RLC_CPU_SECONDS: "${RLC_CPU_SECONDS:-900}"
      RLC_MEMORY_MB: "${RLC_MEMORY_MB:-4000}"
      RLC_MAX_QUEUED: "${RLC_MAX_QUEUED:-200}"
    volumes:
      - rlc-data:/data
    stop_grace_period: 30s
    restart: unless-stopped
volumes:
  rlc-data:
