"""Containers for the task's entities (objects, obstacles, tables, navigation poses)."""
