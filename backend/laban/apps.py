from django.apps import AppConfig


class LabanConfig(AppConfig):
    name = "laban"
    verbose_name = "Laban annotation"
