# Production-shaped stack: PostgreSQL, Redis (broker and cache), web (gunicorn), Celery workers.
#   cp .env.example .env   # then set DJANGO_SECRET_KEY, POSTGRES_PASSWORD, DJANGO_ALLOWED_HOSTS
#   docker compose up -d --build
#   docker compose up -d --scale worker=4          # more workers on this host
# Workers on other machines run the same image with the same DATABASE_URL / REDIS_URL and a
# shared media volume (or object storage for frame arrays; see README "Scaling out").
x-app: &app
  build: .
  env_file: .env
  environment:
    DJANGO_SETTINGS_MODULE: config.settings.prod
    DATABASE_URL: postgres://ems:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}@db:5432/ems
    REDIS_URL: redis://redis:6379/0
    MEDIA_ROOT: /srv/ems/media
  volumes:
    - media:/srv/ems/media
  depends_on:
    db: { condition: service_healthy }
    redis: { condition: service_healthy }
  restart: unless-stopped

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_DB: ems
      POSTGRES_USER: ems
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U ems -d ems"]
      interval: 5s
      retries: 10
    restart: unless-stopped

  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      retries: 10
    restart: unless-stopped

  migrate:
    <<: *app
    command: ["python", "backend/manage.py", "migrate", "--noinput"]
    restart: "no"

  web:
    <<: *app
    command: ["gunicorn", "--chdir", "backend", "config.wsgi:application", "--bind", "0.0.0.0:8000",
              "--workers", "${WEB_CONCURRENCY:-3}", "--timeout", "120"]
    ports:
      - "${PORT:-8000}:8000"
    depends_on:
      migrate: { condition: service_completed_successfully }
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz')"]
      interval: 10s
      retries: 5

  worker:
    <<: *app
    working_dir: /app
    command: ["celery", "-A", "config.celery_app", "worker", "--loglevel=INFO",
              "--concurrency=${WORKER_CONCURRENCY:-2}"]
    depends_on:
      migrate: { condition: service_completed_successfully }
    healthcheck:
      test: ["CMD-SHELL", "celery -A config.celery_app inspect ping -d celery@$$HOSTNAME --timeout 5"]
      interval: 30s
      retries: 3

  flower:
    <<: *app
    profiles: ["monitoring"]
    working_dir: /app
    command: ["celery", "-A", "config.celery_app", "flower", "--port=5555"]
    ports:
      - "5555:5555"

volumes:
  pgdata:
  redisdata:
  media:
