"""YAML configs validated by pydantic: shared field types (``types``), the root model and loading (``loading``).

Kept free of imports so that stage config modules can use ``graspflow.config.types`` while
``graspflow.config.loading`` composes them into the root model.
"""
