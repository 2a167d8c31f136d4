"""Members of the admin group added before the role set is_staff get it now (see
common.signals): the admin role includes the admin site."""

from django.db import migrations


def grant_staff(apps, schema_editor):
    User = apps.get_model("auth", "User")
    User.objects.filter(groups__name="admin", is_staff=False).update(is_staff=True)


class Migration(migrations.Migration):
    dependencies = [("common", "0001_roles")]
    operations = [migrations.RunPython(grant_staff, migrations.RunPython.noop)]
