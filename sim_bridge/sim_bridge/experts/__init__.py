"""Scripted experts that write the monolithic demonstrations."""
