# docker compose up: the rlc service with its SQLite database on a named volume (one host).
# Binding 0.0.0.0 inside the container needs a token: set RLC_TOKEN in the environment or .env.
#
# Profile "postgres": the shared store. PostgreSQL, an API server (its own single worker) and a
# worker service that scales; the workers may as well run on other hosts (README, "Scaling out"):
#   RLC_TOKEN=... RLC_POSTGRES_PASSWORD=... docker compose --profile postgres up -d --scale worker=4 api worker
x-rlc-postgres-store: &postgres-store
  RLC_STORE: "postgres://rlc:${RLC_POSTGRES_PASSWORD:-}@postgres:5432/rlc"
  RLC_CPU_SECONDS: "${RLC_CPU_SECONDS:-900}"
  RLC_MEMORY_MB: "${RLC_MEMORY_MB:-4000}"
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

  postgres:
    profiles: ["postgres"]
    image: postgres:15-bookworm  # Debian 12's PostgreSQL major version
    environment:
      POSTGRES_USER: rlc
      POSTGRES_DB: rlc
      # Required by the image (it refuses to start without one); not checked here, so that the
      # default SQLite `docker compose up` does not need it. URL-encode it if it has @ : / ? # %.
      POSTGRES_PASSWORD: "${RLC_POSTGRES_PASSWORD:-}"
    volumes:
      - rlc-pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "rlc", "-d", "rlc"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  api:
    profiles: ["postgres"]
    build: .
    image: rlc:latest
    ports:
      - "${RLC_API_PUBLISH:-127.0.0.1:8081}:8080"
    environment:
      <<: *postgres-store
      RLC_TOKEN: "${RLC_TOKEN:?set RLC_TOKEN (clients send Authorization: Bearer <token>)}"
      RLC_WORKERS: "1"
      RLC_MAX_QUEUED: "${RLC_MAX_QUEUED:-200}"
    depends_on:
      postgres:
        condition: service_healthy
    stop_grace_period: 30s
    restart: unless-stopped

  # No ports and no container_name, so that `--scale worker=N` can start N of them; each names
  # itself host:pid:random, so their leases never mix.
  worker:
    profiles: ["postgres"]
    image: rlc:latest
    entrypoint: ["rlc", "worker"]
    environment:
      <<: *postgres-store
    depends_on:
      postgres:
        condition: service_healthy
      api:
        condition: service_started  # builds the image and migrates the schema first
    healthcheck:
      disable: true  # the image's check asks /healthz, which only the API answers
    stop_grace_period: 30s
    restart: unless-stopped

volumes:
  rlc-data:
  rlc-pgdata:
