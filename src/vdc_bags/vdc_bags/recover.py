"""Rebuild a bag whose recorder was killed: a complete MCAP file and its metadata.yaml.

A recorder stopped by SIGKILL (or a full disk) leaves an MCAP file without summary and
footer, its last chunk possibly cut, and no ``metadata.yaml``. This reads every record up to
the first one that cannot be read (``bagio.mcap_records``), writes the messages into a new
rosbag2 bag (rosbags' writer: MCAP with summary, metadata.yaml), moves the damaged file
aside as ``<name>.mcap.damaged`` and puts the rebuilt files in its place, like
``ros2 bag reindex`` does for a bag whose data is intact.

Run: ``python -m vdc_bags.recover BAG`` (or ``ros2 run vdc_bags bag_recover BAG``).
Exit code 0 when the bag was rebuilt or was already complete, 1 when nothing was readable.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from vdc_bags.bagio import BagError, has_metadata, mcap_records

DAMAGED = '.damaged'


@dataclass
class Recovery:
    """What a recovery found.

    Attributes:
        path: the bag directory.
        counts: messages recovered per topic.
        last_time: log time of the last recovered message [ns], or None.
        damaged: the files moved aside.
        already_complete: the bag had its metadata.yaml; nothing was done.
    """

    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    last_time: int | None = None
    damaged: list[Path] = field(default_factory=list)
    already_complete: bool = False

    @property
    def total(self) -> int:
        """Messages recovered over all topics."""
        return sum(self.counts.values())


def _files(path: Path) -> list[Path]:
    return sorted(p for p in path.glob('*.mcap'))


def recover(path: Path | str, force: bool = False) -> Recovery:
    """Rebuild ``path`` in place (see the module docstring).

    Args:
        path: rosbag2 directory written by the recorder.
        force: rebuild even if metadata.yaml exists.

    Raises:
        BagError: if ``path`` holds no MCAP file or no readable message.
    """
    from mcap.records import Channel, Message, Schema

    path = Path(path)
    result = Recovery(path)
    if has_metadata(path) and not force:
        result.already_complete = True
        return result
    files = _files(path)
    if not files:
        raise BagError(f'{path}: no .mcap file to recover')
    work = path.with_name(path.name + '.recovering')
    if work.exists():
        shutil.rmtree(work)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(work, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        for file in files:
            schemas: dict[int, Schema] = {}
            channels: dict[int, tuple[str, object]] = {}
            connections: dict[tuple[str, str], object] = {}
            for record in mcap_records(file):
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    schema = schemas.get(record.schema_id)
                    if schema is None:
                        continue
                    msgtype = schema.name
                    if msgtype not in typestore.types:
                        typestore.register(get_types_from_msg(schema.data.decode(), msgtype))
                    key = (record.topic, msgtype)
                    if key not in connections:
                        connections[key] = writer.add_connection(record.topic, msgtype,
                                                                 typestore=typestore)
                    channels[record.id] = (record.topic, connections[key])
                elif isinstance(record, Message) and record.channel_id in channels:
                    topic, conn = channels[record.channel_id]
                    writer.write(conn, record.log_time, record.data)
                    result.counts[topic] = result.counts.get(topic, 0) + 1
                    if result.last_time is None or record.log_time > result.last_time:
                        result.last_time = record.log_time
    finally:
        writer.close()
    if not result.total:
        shutil.rmtree(work)
        raise BagError(f'{path}: no readable message in {", ".join(f.name for f in files)}')
    for file in files:
        aside = file.with_name(file.name + DAMAGED)
        file.rename(aside)
        result.damaged.append(aside)
    for item in work.iterdir():
        target = path / (f'{path.name}.mcap' if item.suffix == '.mcap' else item.name)
        if item.suffix == '.mcap':
            # metadata.yaml names the file after the directory it was written in.
            text = (work / 'metadata.yaml').read_text()
            (work / 'metadata.yaml').write_text(text.replace(item.name, target.name))
        shutil.move(str(item), str(target))
    work.rmdir()
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m vdc_bags.recover BAG [--force]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('bag', type=Path, help='rosbag2 directory of a killed recorder')
    parser.add_argument('--force', action='store_true',
                        help='rebuild even if metadata.yaml exists')
    args = parser.parse_args(argv)
    try:
        result = recover(args.bag, force=args.force)
    except BagError as exc:
        print(f'recover: {exc}', file=sys.stderr)
        return 1
    if result.already_complete:
        print(f'{args.bag}: metadata.yaml present, bag is complete (use --force to rebuild)')
        return 0
    per_topic = ', '.join(f'{t}: {n}' for t, n in sorted(result.counts.items()))
    print(f'{args.bag}: recovered {result.total} messages ({per_topic}); last at '
          f'{(result.last_time or 0) / 1e9:.3f} s; damaged file kept as '
          f'{", ".join(p.name for p in result.damaged)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
