"""Multicyclic active-twist BVI controller."""
