"""Keeps ``is_staff`` in step with the admin role however ``admin`` group membership changes
(the admin site's user form, ``user.groups.add``, ``group.user_set.remove``, a deleted group).
Only joining or leaving the ``admin`` group touches the flag."""

from __future__ import annotations

from typing import Any

from django.contrib.auth import get_user_model
from django.contrib.auth.models import Group
from django.db.models.signals import m2m_changed, pre_delete
from django.dispatch import receiver

from .roles import ADMIN, grant_admin_staff, revoke_admin_staff

_membership = get_user_model().groups.through


def _admin_group_among(group_ids: Any) -> bool:
    return bool(group_ids) and Group.objects.filter(pk__in=group_ids, name=ADMIN).exists()


@receiver(m2m_changed, sender=_membership, dispatch_uid="ems-admin-role-staff")
def admin_membership_changed(
    sender: Any, instance: Any, action: str, reverse: bool, pk_set: Any, **kwargs: Any
) -> None:
    if reverse:  # instance is a group, pk_set holds user ids
        if instance.name != ADMIN:
            return
        if action == "pre_clear":
            instance._ems_members = list(instance.user_set.values_list("pk", flat=True))
        elif action == "post_add":
            grant_admin_staff(pk_set)
        elif action == "post_remove":
            revoke_admin_staff(pk_set)
        elif action == "post_clear":
            revoke_admin_staff(getattr(instance, "_ems_members", ()))
        return
    # instance is a user, pk_set holds group ids
    if action == "pre_clear":
        instance._ems_was_admin = instance.groups.filter(name=ADMIN).exists()
        return
    left = (action == "post_remove" and _admin_group_among(pk_set)) or (
        action == "post_clear" and getattr(instance, "_ems_was_admin", False)
    )
    if action == "post_add" and _admin_group_among(pk_set):
        grant_admin_staff([instance.pk])
    elif left:
        revoke_admin_staff([instance.pk])
    else:
        return
    # The caller's user object is stale otherwise (a later save() would write the old flag).
    instance.is_staff = (
        get_user_model().objects.filter(pk=instance.pk).values_list("is_staff", flat=True).first()
        or False
    )


@receiver(pre_delete, sender=Group, dispatch_uid="ems-admin-group-deleted")
def admin_group_deleted(sender: Any, instance: Group, **kwargs: Any) -> None:
    if instance.name != ADMIN:
        return
    members = list(instance.user_set.values_list("pk", flat=True))
    get_user_model().objects.filter(pk__in=members, is_superuser=False).update(is_staff=False)
