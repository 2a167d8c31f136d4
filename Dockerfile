# Image for web and worker (docker-compose.yml). Frontend built in a first stage.
FROM node:20-slim AS frontend
WORKDIR /app/frontend
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY frontend/ ./
RUN npm run build

FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1
WORKDIR /app
COPY pyproject.toml README.md ./
COPY backend/ backend/
COPY workers/ workers/
RUN pip install --no-cache-dir . && useradd --create-home ems
COPY --from=frontend /app/frontend/dist frontend/dist
RUN DJANGO_SECRET_KEY=collectstatic-only-$(date +%s)-not-a-secret-just-long-enough-for-the-check \
    DJANGO_SETTINGS_MODULE=config.settings.prod python backend/manage.py collectstatic --noinput
RUN mkdir -p /srv/ems/media && chown ems /srv/ems/media
USER ems
EXPOSE 8000
